// libFuzzer target: the .sto/.mot reader (stance/io/storage.hpp) on arbitrary bytes.
// Contract: the input is read, or rejected with stance::io::FileError or std::invalid_argument; any
// other exception, a crash, a sanitizer report, a timeout or a runaway allocation is a finding. A
// table that is read must also be one the rest of stance can trust (sizes agree, time finite and
// strictly increasing): a wrong table that looks right is worse than a crash. Built and run by
// scripts/fuzz.

#include <stance/io/storage.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

void check_table(const stance::io::Table& table) {
  check(!table.time.empty());
  check(table.values.rows() == table.rows());
  check(table.values.cols() == static_cast<Eigen::Index>(table.labels.size()));
  for (std::size_t r = 0; r < table.time.size(); ++r) {
    check(std::isfinite(table.time[r]));
    check(r == 0 || table.time[r] > table.time[r - 1]);
  }
  for (const std::string& label : table.labels) check(!label.empty());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  stance::io::ReadOptions strict;
  strict.merge_repeated_rows = false;
  for (const stance::io::ReadOptions& options : {stance::io::ReadOptions{}, strict}) {
    try {
      const stance::io::Table table = stance::io::read_storage_text(text, "fuzz.mot", options);
      check_table(table);
      (void)stance::io::angles_in_degrees(table);
    } catch (const stance::io::FileError&) {
    } catch (const std::invalid_argument&) {
    }
  }
  return 0;
}
