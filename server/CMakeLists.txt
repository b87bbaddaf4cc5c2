# dlcc_server: the HTTP API of dlccd (routes, auth, limits, metrics, config); dlccd: its main.

# The shipped example jobs, compiled in (GET /v1/examples). One line per file, no globbing.
set(DLCC_EXAMPLES
  arm2-circle arm2-line arm2-line-explicit-start arm2-line-rigid-payload arm2-line-solver-options
  biped10-circle
  biped10-circle-walking
  biped10-line
  biped10-line-legs-swaying
  biped10-line-split-stance
  biped10-line-walking
  joint-path
  panda-redundant-turn
  panda-turn-optimal planar-chain-arm
  planar-chain-waypoints
  ur5-tray-level
  urdf-arm6-line)
set(example_sources)
set(DLCC_EXAMPLE_DECLARATIONS "")
set(DLCC_EXAMPLE_ENTRIES "")
foreach(example ${DLCC_EXAMPLES})
  string(MAKE_C_IDENTIFIER ${example} symbol)
  dlcc_embed_text(${PROJECT_SOURCE_DIR}/schemas/examples/valid/${example}.json
    dlcc::server::internal kExample_${symbol} source)
  list(APPEND example_sources ${source})
  string(APPEND DLCC_EXAMPLE_DECLARATIONS "extern const char* const kExample_${symbol};\n")
  string(APPEND DLCC_EXAMPLE_ENTRIES "      {\"${example}\", internal::kExample_${symbol}},\n")
endforeach()
# The web dashboard served at `/`, built from clients/dashboard at configure time (top level).
dlcc_embed_text(${DLCC_DASHBOARD_DIST}/dashboard.html
  dlcc::server::internal kDashboardHtml dashboard_cc)
# The API's own description, served at /openapi.yaml.
dlcc_embed_text(${PROJECT_SOURCE_DIR}/schemas/openapi.yaml
  dlcc::server::internal kOpenApiYaml openapi_cc)
configure_file(examples.cc.in ${CMAKE_CURRENT_BINARY_DIR}/examples.cc @ONLY)

add_library(dlcc_server
  config.cc
  metrics.cc
  views.cc
  http_api.cc
  http_api_jobs.cc
  http_api_studies.cc
  http_front.cc
  ${CMAKE_CURRENT_BINARY_DIR}/examples.cc
  ${example_sources}
  ${dashboard_cc}
  ${openapi_cc}
)
target_include_directories(dlcc_server PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(dlcc_server PUBLIC ${HTTPLIB_CFLAGS_OTHER})
target_link_libraries(dlcc_server
  PUBLIC dlcc_jobs PkgConfig::HTTPLIB spdlog::spdlog
  PRIVATE dlcc_warnings CLI11::CLI11 tomlplusplus::tomlplusplus)

add_executable(dlccd main.cc)
target_link_libraries(dlccd PRIVATE dlcc_server dlcc_warnings)
