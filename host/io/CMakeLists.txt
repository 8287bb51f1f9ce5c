# Frame sources and sinks: serial, SocketCAN, raw and candump logs, outputs; the
# pipeline (decode -> calibrate -> estimate), the session (the C++ API) and the TOML config file.
find_package(ZLIB REQUIRED)
add_library(ahrs_io STATIC src/board_client.cpp src/candump_log.cpp src/config.cpp src/live_sources.cpp
            src/log_source.cpp src/options.cpp src/output.cpp src/pipeline.cpp
            src/raw_log.cpp src/record_builder.cpp src/sample_clock.cpp src/session.cpp
            src/startup_null.cpp)
target_include_directories(ahrs_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_io PUBLIC ahrs_host_core ahrs_hal_linux ahrs_estimator ahrs_cal
                      ahrs_common ZLIB::ZLIB PRIVATE ahrs_warnings)

# The embedding example (built with the tree, so CI keeps it compiling).
add_executable(ahrs_embed_example examples/embed_example.cpp)
target_link_libraries(ahrs_embed_example PRIVATE ahrs_io ahrs_warnings)
