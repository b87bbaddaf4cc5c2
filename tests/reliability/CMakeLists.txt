# Fault injection, load and security tests of dlccd (issue 9), Python 3 standard library only.
# Each script starts its own dlccd processes (127.0.0.1 port 0, temporary data directories) from
# the binary passed with --dlccd, and kills them by PID. Heavy on 2 cores, so RUN_SERIAL.
# Run alone: ctest --test-dir build -L reliability --output-on-failure
find_package(Python3 COMPONENTS Interpreter REQUIRED)
set(_dlcc_rel_bins --dlccd $<TARGET_FILE:dlccd> --cli $<TARGET_FILE:dlcc>)

# 20 kill -9 trials at random points of the job life cycle (about 1 min; the seed is printed).
add_test(NAME reliability_kill9_trials
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/kill9_trials.py
                 ${_dlcc_rel_bins} --trials 20)
set_tests_properties(reliability_kill9_trials PROPERTIES
                     LABELS "reliability;integration" TIMEOUT 420 RUN_SERIAL TRUE)

# 10,000 submissions from 16 concurrent clients, every accepted job stored once (about 30 s).
add_test(NAME reliability_load
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/load_test.py
                 ${_dlcc_rel_bins} --jobs 10000 --clients 16)
set_tests_properties(reliability_load PROPERTIES
                     LABELS "reliability;integration" TIMEOUT 400 RUN_SERIAL TRUE)

# Slow loris, disconnects, SQLite locked, full disk (tmpfs; skipped unless root, failed instead
# when DLCC_TEST_REQUIRE_SERVICES is set), time limit,
# auth on every route, traversal, archive members, input limits (about 1.5 min).
add_test(NAME reliability_faults
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/faults_test.py
                 ${_dlcc_rel_bins} -v)
set_tests_properties(reliability_faults PROPERTIES
                     LABELS "reliability;integration" TIMEOUT 600 RUN_SERIAL TRUE)
