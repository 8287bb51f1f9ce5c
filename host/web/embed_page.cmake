# Writes the live page's files into a C++ source as raw string literals (host/web/CMakeLists.txt).
file(READ ${HTML} _html)
file(READ ${JS} _js)
file(WRITE ${OUT}
     "// Generated from host/web/page/ by embed_page.cmake: do not edit.\n"
     "#include \"page_assets.hpp\"\n"
     "namespace ahrs::web {\n"
     "const std::string_view kIndexHtml = R\"ahrs_page(${_html})ahrs_page\";\n"
     "const std::string_view kLiveJs = R\"ahrs_page(${_js})ahrs_page\";\n"
     "}  // namespace ahrs::web\n")
