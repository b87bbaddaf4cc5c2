cmake_minimum_required(VERSION 3.25)
project(dlcc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(DLCC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DLCC_SANITIZE_THREAD "Build with ThreadSanitizer (not together with DLCC_SANITIZE)" OFF)
option(DLCC_SANITIZE_ENGINE "With DLCC_SANITIZE or DLCC_SANITIZE_THREAD: instrument the numerics (engine/) too; OFF keeps only its parallel starts instrumented (engine/CMakeLists.txt)" ON)
option(DLCC_BUILD_FUZZERS "Build the libFuzzer targets (clang; instruments everything)" OFF)
option(DLCC_WERROR "Treat warnings as errors (CI)" OFF)
option(DLCC_BUILD_TESTS "Build the tests" ON)
option(DLCC_BUILD_BENCHMARKS "Build the benchmarks" ON)

# Warnings for our own targets only, never for vendor headers.
add_library(dlcc_warnings INTERFACE)
target_compile_options(dlcc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  $<$<BOOL:${DLCC_WERROR}>:-Werror>)

if(DLCC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DLCC_BUILD_FUZZERS)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DLCC_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(Ceres 2.1 REQUIRED CONFIG)
find_package(SUNDIALS 6.4 REQUIRED CONFIG COMPONENTS cvodes nvecserial sunmatrixdense sunlinsoldense)
find_package(urdfdom REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CLP REQUIRED IMPORTED_TARGET clp)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)
find_library(GLPK_LIBRARY glpk REQUIRED)
add_library(dlcc_glpk INTERFACE)
target_include_directories(dlcc_glpk INTERFACE ${GLPK_INCLUDE_DIR})
target_link_libraries(dlcc_glpk INTERFACE ${GLPK_LIBRARY})
find_package(Threads REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(LibArchive REQUIRED)
find_package(spdlog REQUIRED)
find_package(tomlplusplus REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET libpqxx)
include(cmake/embed_text.cmake)

if(DLCC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(DLCC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# The web dashboard and the offline report template (clients/dashboard) are built from their
# sources into the build tree at configure time and compiled into dlccd and dlcc_jobs; their
# output is never kept in the repository. Needs Node.js and `npm ci` in clients/dashboard
# (deploy/build.sh does it).
find_program(NODE node REQUIRED)
set(DLCC_DASHBOARD_DIST ${CMAKE_BINARY_DIR}/dashboard)
set(dashboard_dir ${PROJECT_SOURCE_DIR}/clients/dashboard)
execute_process(COMMAND ${NODE} build.mjs --out ${DLCC_DASHBOARD_DIST}
                WORKING_DIRECTORY ${dashboard_dir} RESULT_VARIABLE dashboard_result
                OUTPUT_VARIABLE dashboard_output ERROR_VARIABLE dashboard_output)
if(NOT dashboard_result EQUAL 0)
  message(FATAL_ERROR "building the dashboard failed (run `npm ci` in clients/dashboard):\n${dashboard_output}")
endif()
foreach(source build.mjs package-lock.json src/api.js src/app.js src/dashboard.html src/jsonpos.js
               src/plots.js src/report.html src/report.js src/result-view.js src/style.css src/util.js
               src/views/common.js src/views/job.js src/views/jobs.js src/views/schedules.js
               src/views/submit.js src/views/sweeps.js)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${dashboard_dir}/${source})
endforeach()

add_subdirectory(engine)
add_subdirectory(jobs)
add_subdirectory(server)
add_subdirectory(clients/cli)
add_subdirectory(schemas)
if(DLCC_BUILD_TESTS OR DLCC_BUILD_BENCHMARKS)
  add_subdirectory(tests)
endif()
if(DLCC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
