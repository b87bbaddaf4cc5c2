add_executable(dlcc main.cc solve_command.cc)
target_link_libraries(dlcc PRIVATE dlcc_jobs CLI11::CLI11 dlcc_warnings)
install(TARGETS dlcc)
