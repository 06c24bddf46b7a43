// Catch2 2.13 on Debian ships no main with benchmarking support; this is ours.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

int main(int argc, char* argv[]) { return Catch::Session().run(argc, argv); }
