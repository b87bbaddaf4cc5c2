# libFuzzer targets (clang only; -DDLCC_BUILD_FUZZERS=ON builds everything with
# -fsanitize=fuzzer-no-link,address,undefined). Run: tests/fuzz/run.sh BUILD_DIR SECONDS.
foreach(target fuzz_job_decoder fuzz_sweep_schedule fuzz_cron)
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE dlcc_jobs)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
