# Frame sources and sinks: serial, SocketCAN, raw and candump logs, outputs; the
# pipeline (decode -> calibrate -> estimate), the session (the C++ API) and the TOML config file.
find_package(ZLIB REQUIRED)
find_package(tomlplusplus REQUIRED)
add_library(ahrs_io STATIC src/candump_log.cpp src/config.cpp src/live_sources.cpp
            src/log_source.cpp src/output.cpp src/pipeline.cpp src/raw_log.cpp src/session.cpp)
target_include_directories(ahrs_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_io PUBLIC ahrs_hal_linux ahrs_estimator ahrs_cal ahrs_common ZLIB::ZLIB
                      PRIVATE tomlplusplus::tomlplusplus ahrs_warnings)

# The embedding example (built with the tree, so CI keeps it compiling).
add_executable(ahrs_embed_example examples/embed_example.cpp)
target_link_libraries(ahrs_embed_example PRIVATE ahrs_io ahrs_warnings)

# Installation for the embedded computer (`cmake --install build --prefix /usr/local`): the
# systemd unit, the sysusers.d entry for its user, an example configuration and the docs. The
# `ahrs` program itself is installed by host/app. The files live in host/app/systemd/.
set(_systemd_dir ${PROJECT_SOURCE_DIR}/host/app/systemd)
configure_file(${_systemd_dir}/ahrs.service.in ${CMAKE_CURRENT_BINARY_DIR}/ahrs.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ahrs.service
        DESTINATION lib/systemd/system COMPONENT service)
install(FILES ${_systemd_dir}/ahrs.sysusers DESTINATION lib/sysusers.d
        RENAME ahrs.conf COMPONENT service)
install(FILES ${_systemd_dir}/ahrs.toml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/ahrs
        COMPONENT service)
install(FILES ${PROJECT_SOURCE_DIR}/docs/host.md DESTINATION ${CMAKE_INSTALL_DOCDIR}
        COMPONENT service)
