#pragma once
/// Coordinate functions of an .osim file: Constant, LinearFunction, PolynomialFunction, SimmSpline and
/// NaturalCubicSpline (both read as `CoordinateFunction::simm_spline`: OpenSim's NaturalCubicSpline
/// fits SimmSpline's end conditions), MultiplierFunction, wherever they appear (a joint's transform
/// axis, a coupler).

#include "stance/io/detail/osim_xml.hpp"
#include "stance/model/coordinate_function.hpp"

#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace stance::io::detail::osim {

/// The function element of `parent`: the one element inside a <`wrapper`> child (2.x/3.x
/// <function>, <coupled_coordinates_function>), else the one element child not in `others` (4.x).
/// Null when there is none.
inline pugi::xml_node function_element(const TextReader& text, const pugi::xml_node& parent, const char* wrapper,
                                       const std::set<std::string>& others, const std::string& owner) {
  std::vector<pugi::xml_node> candidates;
  if (const pugi::xml_node w = child(parent, wrapper)) {
    candidates = child_elements(w);
  } else {
    for (const pugi::xml_node& c : child_elements(parent))
      if (!others.count(c.name())) candidates.push_back(c);
  }
  if (candidates.size() > 1)
    fail_at(text.at(candidates[1]), owner, ": more than one function (<", candidates[0].name(), "> and <",
            candidates[1].name(), ">)");
  return candidates.empty() ? pugi::xml_node() : candidates[0];
}

/// The coordinate function of element `el` (one of the kinds above); `owner` names it in messages.
/// @throws FileError at the element for an unknown kind, missing or malformed values, or functions
///         nested more than 32 deep.
inline CoordinateFunction<double> read_function(const TextReader& text, const pugi::xml_node& el, const std::string& owner,
                                                int depth = 0) {
  const std::string kind = el.name();
  if (depth > 32) fail_at(text.at(el), owner, ": functions nested more than 32 deep");
  try {
    if (kind == "Constant")
      return CoordinateFunction<double>::constant(text.scalar(text.required(el, "value", owner), owner));
    if (kind == "LinearFunction") {
      const std::vector<double> c = text.numbers(text.required(el, "coefficients", owner), owner, std::size_t(2));
      return CoordinateFunction<double>::linear(c[0], c[1]);
    }
    if (kind == "PolynomialFunction") {
      const pugi::xml_node ce = text.required(el, "coefficients", owner);
      std::vector<double> c = text.numbers(ce, owner);
      if (c.empty()) fail_at(text.at(ce), owner, ": <PolynomialFunction> has no coefficients");
      return CoordinateFunction<double>::polynomial(std::move(c));
    }
    if (kind == "SimmSpline" || kind == "NaturalCubicSpline") {
      std::vector<double> x = text.numbers(text.required(el, "x", owner), owner);
      std::vector<double> y = text.numbers(text.required(el, "y", owner), owner);
      if (x.size() != y.size())
        fail_at(text.at(el), owner, ": <", kind, "> has ", x.size(), " x values but ", y.size(), " y values");
      if (x.size() < 2) fail_at(text.at(el), owner, ": <", kind, "> needs at least 2 knots, has ", x.size());
      return CoordinateFunction<double>::simm_spline(std::move(x), std::move(y));
    }
    if (kind == "MultiplierFunction") {
      const pugi::xml_node inner = function_element(text, el, "function", {"scale"}, owner);
      if (!inner) fail_at(text.at(el), owner, ": <MultiplierFunction> has no inner <function>");
      const double scale = text.scalar_or(el, "scale", owner, 1.0);
      return CoordinateFunction<double>::multiplier(scale, read_function(text, inner, owner, depth + 1));
    }
  } catch (const std::invalid_argument& e) {  // e.g. spline knots not increasing
    fail_at(text.at(el), owner, ": <", kind, ">: ", e.what());
  }
  fail_at(text.at(el), owner, ": function kind ", single_quoted(kind),
          " is not supported (Constant, LinearFunction, PolynomialFunction, SimmSpline, NaturalCubicSpline, "
          "MultiplierFunction are)");
}

}  // namespace stance::io::detail::osim
