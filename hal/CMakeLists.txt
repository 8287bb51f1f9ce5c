# Hardware abstraction: interfaces (include/), target backends (stm32f4/, cross only), real Linux
# backends (linux/) and test doubles (fake/), host only.
add_library(ahrs_hal INTERFACE)
target_include_directories(ahrs_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_hal INTERFACE ahrs_common)

if(AHRS_TARGET_FIRMWARE)
  add_subdirectory(stm32f4)
else()
  add_subdirectory(linux)
  add_subdirectory(fake)
endif()
