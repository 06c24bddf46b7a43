#pragma once
// What stance's command-line programs share: flag parsing with clear messages, and contact models
// by name. Bad command lines throw UsageError (exit code 2); missing files throw io::FileError naming
// the flag that gave them (exit code 1).

#include <stance/contact/registry.hpp>
#include <stance/trial/inverse_dynamics.hpp>
#include <stance/trial/analyze.hpp>
#include <stance/trial/setup.hpp>
#include <stance/trial/trial.hpp>
#include <stance/io/file_error.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace stance::tool {

/// A bad command line: reported with exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Runs a command's body and turns its exceptions into the exit codes of every stance command: 2 for a
/// bad command line (UsageError), 1 for any other failure, with the message on `err` after
/// "<program>: ". The body returns the exit code of a run that did not throw.
template <class Body> int run_command(const char* program, std::ostream& err, Body&& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    err << program << ": " << e.what() << "\n";
    return 2;
  } catch (const trial::TrialInputError& e) {  // inputs that do not go together: a bad command line too
    err << program << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << program << ": " << e.what() << "\n";
    return 1;
  }
}

/// Which flags a program takes: with one value, repeatable with a value, or switches without one.
struct FlagSpec {
  std::vector<std::string> with_value;
  std::vector<std::string> repeatable;
  std::vector<std::string> switches;  ///< "--help" is always one, "-h" its alias
};

/// The parsed command line.
class CommandLine {
 public:
  bool has(const std::string& flag) const { return value_.count(flag) > 0; }
  const std::string& get(const std::string& flag) const { return value_.at(flag); }
  /// The values of a repeatable flag, in command-line order.
  std::vector<std::string> list(const std::string& flag) const {
    const auto it = values_.find(flag);
    return it == values_.end() ? std::vector<std::string>{} : it->second;
  }
  bool on(const std::string& flag) const { return switches_.count(flag) > 0; }

  /// @throws UsageError for an unknown flag, a flag without its value, or a one-value flag given twice.
  static CommandLine parse(const std::vector<std::string>& args, const FlagSpec& spec) {
    const auto in = [](const std::vector<std::string>& list, const std::string& f) {
      return std::find(list.begin(), list.end(), f) != list.end();
    };
    CommandLine c;
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& f = args[i];
      if (f == "--help" || f == "-h" || in(spec.switches, f)) {
        c.switches_.insert(f == "-h" ? "--help" : f);
      } else if (in(spec.with_value, f) || in(spec.repeatable, f)) {
        if (i + 1 >= args.size() || args[i + 1].rfind("--", 0) == 0) throw UsageError("flag " + f + " needs a value");
        const std::string& v = args[++i];
        if (in(spec.repeatable, f)) {
          c.values_[f].push_back(v);
        } else {
          if (c.has(f)) throw UsageError("flag " + f + " is given twice");
          c.value_[f] = v;
        }
      } else {
        throw UsageError("unknown argument '" + f + "' (see --help)");
      }
    }
    return c;
  }

 private:
  std::map<std::string, std::string> value_;
  std::map<std::string, std::vector<std::string>> values_;
  std::set<std::string> switches_;
};

/// The whole of `text` as a finite number, or UsageError naming `flag`.
inline double number_of(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v)) throw UsageError("flag " + flag + ": '" + text + "' is not a finite number");
  return v;
}

inline double parse_number(const CommandLine& a, const std::string& flag, double fallback) {
  return a.has(flag) ? number_of(flag, a.get(flag)) : fallback;
}

inline int parse_positive_int(const CommandLine& a, const std::string& flag, int fallback) {
  if (!a.has(flag)) return fallback;
  const std::string& s = a.get(flag);
  const double v = number_of(flag, s);
  if (v != std::floor(v) || v < 1 || v > 1000000) throw UsageError("flag " + flag + ": '" + s + "' is not a positive integer");
  return static_cast<int>(v);
}

inline std::string one_of(const std::string& flag, const std::string& s, const std::vector<std::string>& choices) {
  if (std::find(choices.begin(), choices.end(), s) != choices.end()) return s;
  std::string list;
  for (const std::string& c : choices) list += (list.empty() ? "" : "|") + c;
  throw UsageError("flag " + flag + ": '" + s + "' is not one of " + list);
}

inline std::string parse_choice(const CommandLine& a, const std::string& flag, const std::vector<std::string>& choices,
                                const std::string& fallback) {
  return a.has(flag) ? one_of(flag, a.get(flag), choices) : fallback;
}

inline std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(s);
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

/// A `NAME=a,b,c` value of `flag` as the name and the list.
inline std::pair<std::string, std::vector<std::string>> parse_named_list(const std::string& flag, const std::string& value) {
  const std::size_t eq = value.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == value.size())
    throw UsageError("flag " + flag + ": '" + value + "' is not NAME=item,item,...");
  return {value.substr(0, eq), split_list(value.substr(eq + 1))};
}

inline bool iequal(const std::string& a, const std::string& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

/// Checks that an input file exists before a reader gets it (trial::require_input_file), so that
/// the message says which flag or setup element named it.
inline void require_file(const std::string& path, const std::string& what) { trial::require_input_file(path, what); }

/// The contact models by their command-line names, in the order the papers list them.
/// The names of the contact models (`contact::contact_models()`), in their order.
inline const std::vector<std::string>& contact_model_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const contact::ContactModelEntry<double>& m : contact::contact_models()) out.emplace_back(m.name);
    return out;
  }();
  return names;
}

/// `usage` with its "@CONTACT_MODELS@" replaced by the contact models' names joined by `separator`.
inline std::string with_contact_models(const std::string& usage, const char* separator) {
  static const std::string token = "@CONTACT_MODELS@";
  std::string out = usage;
  for (std::size_t at; (at = out.find(token)) != std::string::npos;) out.replace(at, token.size(), contact::contact_model_list(separator));
  return out;
}

/// The requests a command answers before it runs: `--help` (or no arguments), the usage text with the
/// contact models listed (joined by `separator`); `--list-models`, one line per contact model,
/// tab-separated: name, "hard" or "weighted", description. Returns the exit code when it answered
/// one (2 for no arguments, else 0), nothing when the command is to run.
inline std::optional<int> answer_help(const CommandLine& a, bool no_arguments, const char* usage, const char* separator,
                                      std::ostream& out) {
  if (a.on("--help") || no_arguments) {
    out << with_contact_models(usage, separator);
    return no_arguments ? 2 : 0;
  }
  if (a.on("--list-models")) {
    for (const contact::ContactModelEntry<double>& m : contact::contact_models())
      out << m.name << '\t' << (m.solve == contact::Solve::Hard ? "hard" : "weighted") << '\t' << m.description << '\n';
    return 0;
  }
  return std::nullopt;
}

/// The contact rows of `--policy paper|opensim` (trial::row_options_for).
inline contact::RowOptions row_options_for_policy(const std::string& policy) {
  return trial::row_options_for(policy == "opensim" ? trial::Policy::OpenSim : trial::Policy::Paper);
}

/// The summary's line on the model's locked coordinates (trial::locked_coordinates_note).
inline std::string locked_coordinates_note(const Model<double>& model, bool freed) {
  return trial::locked_coordinates_note(model, freed);
}

}  // namespace stance::tool
