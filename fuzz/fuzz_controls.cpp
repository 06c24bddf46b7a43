// libFuzzer target: the ControlSet XML reader (stance/io/controls.hpp) on arbitrary bytes, and the
// evaluation of every control that is read, at its nodes, between and beyond them, and its lookup by
// actuator name. Contract: the input is read, or rejected with stance::io::FileError or
// std::invalid_argument; any other exception, a crash, a sanitizer report, a timeout or a runaway
// allocation is a finding. A control the reader accepts has nodes at increasing finite times, so its
// evaluation at a finite time must not throw at all: an exception there is a finding too. Built and
// run by scripts/fuzz.

#include <stance/io/controls.hpp>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  stance::io::ControlSet set;
  try {
    set = stance::io::read_controls_text(text, "fuzz/controls.xml");
  } catch (const stance::io::FileError&) {
    return 0;
  } catch (const std::invalid_argument&) {
    return 0;
  }
  for (const stance::io::ControlLinear& c : set.controls) {
    (void)set.try_find(c.actuator);
    // Midpoints as halves added, which cannot overflow for finite times.
    const double first = c.t.front(), last = c.t.back();
    for (const double time : {first - 1.0, first, 0.5 * first + 0.5 * last, last, last + 1.0}) (void)c.value(time);
    for (std::size_t i = 0; i + 1 < c.t.size() && i < 64; ++i) (void)c.value(0.5 * c.t[i] + 0.5 * c.t[i + 1]);
  }
  return 0;
}
