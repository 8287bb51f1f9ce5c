# ahrs-board-sim: the firmware app on the Linux backends and the simulator (sim/: scenarios,
# sensor model, ADS8344 emulator; host only). A host program: its scenario file is read with the
# host's TOML reader and its errors are the host's (host/core).
add_subdirectory(sim)
find_package(CLI11 REQUIRED)

# The simulator's pieces as a library, so tests can use the scenario file parser and the
# calibration writer directly.
add_library(ahrs_board_sim STATIC src/sim_config.cpp src/board_sim.cpp)
target_include_directories(ahrs_board_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ahrs_board_sim PUBLIC ahrs_fw_app ahrs_sim ahrs_hal_linux ahrs_host_core
                      ahrs_common PRIVATE ahrs_warnings)

add_executable(ahrs-board-sim src/main.cpp)
target_link_libraries(ahrs-board-sim PRIVATE ahrs_board_sim CLI11::CLI11 ahrs_warnings)
# GCC 12 reports a false "potential null pointer dereference" inside CLI11's inlined helpers.
set_source_files_properties(src/main.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
install(TARGETS ahrs-board-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
