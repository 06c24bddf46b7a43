// libFuzzer target: the AnalyzeTool setup reader (stance/io/analyze_setup.hpp) on arbitrary bytes,
// with its file names resolved against the folder of the name the text is given, as for a file.
// Contract: the input is read, or rejected with stance::io::FileError or std::invalid_argument; any
// other exception, a crash, a sanitizer report, a timeout or a runaway allocation is a finding. Built
// and run by scripts/fuzz.

#include <stance/io/analyze_setup.hpp>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)stance::io::read_analyze_setup_text(text, "fuzz/setup.xml");
  } catch (const stance::io::FileError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
