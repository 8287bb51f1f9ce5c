// Force-included (-include) into the TOML-using libraries of the fuzz build: compiles toml++ from
// its headers, so that its parser is instrumented too, instead of calling Debian's shared build.
// A forced include comes after the command line's -D options, among them the -DTOML_HEADER_ONLY=0
// that toml++'s CMake package adds.
#undef TOML_HEADER_ONLY
#define TOML_HEADER_ONLY 1
#undef TOML_SHARED_LIB
