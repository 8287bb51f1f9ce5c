# The `ahrs` program: thin wiring of subcommands (one file each, cmd_<name>.cpp).
find_package(CLI11 REQUIRED)
add_executable(ahrs main.cpp cmd_board.cpp cmd_calibrate.cpp cmd_calibrate_live.cpp cmd_estimate.cpp cmd_eval.cpp cmd_plot.cpp
               cmd_record.cpp cmd_replay.cpp cmd_run.cpp cmd_version.cpp)
target_include_directories(ahrs PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ahrs PRIVATE CLI11::CLI11 ahrs_estimator ahrs_eval ahrs_cal ahrs_io ahrs_web
                      ahrs_hal_linux ahrs_common ahrs_warnings)
# Component `ahrs`: the Debian package of that name (packaging/).
install(TARGETS ahrs RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT ahrs)
