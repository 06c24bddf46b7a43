#include "programs.hpp"

#include <iostream>

int main(int argc, char** argv) { return stance::tool::stance_iaa({argv + 1, argv + argc}, std::cout, std::cerr); }
