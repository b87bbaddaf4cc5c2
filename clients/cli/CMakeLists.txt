add_executable(dlcc main.cc solve_command.cc remote.cc)
target_compile_options(dlcc PRIVATE ${HTTPLIB_CFLAGS_OTHER})
target_link_libraries(dlcc PRIVATE dlcc_jobs CLI11::CLI11 PkgConfig::HTTPLIB dlcc_warnings)
install(TARGETS dlcc)
