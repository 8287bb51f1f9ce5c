# The live attitude page (`--http`): a read-only HTTP server (Debian's cpp-httplib) that serves
# the page, Debian's three.js and a Server-Sent Events stream at the display rate.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# The page is ours and is compiled in (page/), so the program serves the page it was built with.
set(_page_cpp ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cpp)
add_custom_command(
  OUTPUT ${_page_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_page_cpp} -DHTML=${CMAKE_CURRENT_SOURCE_DIR}/page/index.html
          -DJS=${CMAKE_CURRENT_SOURCE_DIR}/page/live.js -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS page/index.html page/live.js embed_page.cmake
  COMMENT "Embedding the live page")

add_library(ahrs_web STATIC src/address.cpp src/client_queue.cpp src/event.cpp
            src/live_server.cpp ${_page_cpp})
target_include_directories(ahrs_web PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ahrs_web PUBLIC ahrs_io ahrs_host_core PRIVATE PkgConfig::CPP_HTTPLIB
                      ahrs_warnings)
