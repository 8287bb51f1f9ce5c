# ahrs_host_core: what every host program shares below its own code: the result type with a
# message (ahrs/host/expected.hpp) and the TOML reader with one error format
# (ahrs/host/toml_reader.hpp). The host libraries use it, and so does the simulated board
# (firmware/board/linux), which is a host program too. It depends on common/ only.
find_package(tomlplusplus REQUIRED)
add_library(ahrs_host_core STATIC src/expected.cpp src/output_file.cpp src/toml_reader.cpp)
target_include_directories(ahrs_host_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_host_core PUBLIC ahrs_common tomlplusplus::tomlplusplus
                      PRIVATE ahrs_warnings)
