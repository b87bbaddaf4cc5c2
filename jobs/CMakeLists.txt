# dlcc_jobs: job descriptions (decoding, validation) and result documents.
add_library(dlcc_jobs
  json_reader.cc
  job_decoder.cc
  solver_decoder.cc
  result_json.cc
)
target_include_directories(dlcc_jobs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dlcc_jobs
  PUBLIC dlcc_engine nlohmann_json::nlohmann_json
  PRIVATE dlcc_warnings)
