#pragma once
/// Evaluation of a `GeometryPath` for any scalar (double, float, autodiff), allocation-free with a
/// `PathWorkspace` sized once (docs/muscles.md):
/// - `compute_path` (after forward_kinematics(model, data, q)): the active points, their ground
///   positions, each segment's length and direction, and the length L(q) = Σ segments;
/// - `lengthening_speed` (after forward_kinematics(model, data, q, u) and compute_path): L̇;
/// - `add_generalized_force`: τ += T·g(q), g the unit-tension generalized force on every mobility
///   (docs/muscles.md#force), so that g = −∂L/∂q and L̇ = −g·u wherever every moving point's
///   coordinate is inside its range (docs/muscles.md#moving-points);
/// - `coupling_vector` and `moment_arm`: MuscleAnalysis' moment arm r_k = c_kᵀ g under the model's
///   coordinate couplers.
///
/// The seam for wrapping: compute_path selects the active points (`select_active_points`), then
/// wraps (`apply_path_wraps`), then measures the segments (`measure_segments`). A wrap inserts its two
/// points, fixed in the wrap object's body, between two active points with `PathWorkspace::insert`
/// and marks the segment between them with its arc length (`ActivePoint::arc_length_to_next`): the
/// length adds the arc instead of the chord, and since both points are on one body the pair exerts no
/// force on each other (the point-pair rule); the segments into and out of the wrap are ordinary.

#include "stance/algorithm/jacobian.hpp"
#include "stance/model/coordinate_coupler.hpp"
#include "stance/model/model.hpp"
#include "stance/muscle/path.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace stance::muscle {

/// One point of the current path.
template <class S> struct ActivePoint {
  int point = -1;    ///< index into GeometryPath::points; −1 for a point a wrap inserted
  int wrap = -1;     ///< index into GeometryPath::wraps for a wrap point, else −1
  int body = 0;      ///< model body index
  int coordinate = -1;  ///< a moving point's coordinate (its mobility gets the coordinate term), else −1
  Vector3<S> p_BoP_B = Vector3<S>::Zero();   ///< location in the body (m), at the clamped coordinate
  Vector3<S> dp_dq_B = Vector3<S>::Zero();   ///< moving: ∂p_BoP_B/∂q_c at the unclamped q_c (m/rad or m/m)
  Vector3<S> p_GoP_G = Vector3<S>::Zero();   ///< position in ground (m)
  /// Segment to the next active point: unit direction in ground (toward the next point) and length
  /// (m). NaN direction when the two points coincide, as OpenSim's.
  Vector3<S> e_G = Vector3<S>::Zero();
  S segment_length = S(0);
  /// Set by a wrap on its first point: the segment to the next (the wrap's second point) measures
  /// this arc length (m) instead of its chord. Negative: an ordinary segment.
  S arc_length_to_next = S(-1);
};

/// Every workspace of one path's evaluation, allocated at construction. A workspace of capacity n
/// serves every path of the same model whose points plus two per wrap number at most n.
template <class S> struct PathWorkspace {
  PathWorkspace(const Model<S>& model, const GeometryPath& path)
      : PathWorkspace(model, static_cast<int>(path.points.size() + 2 * path.wraps.size())) {}
  /// @throws std::invalid_argument for a negative capacity.
  PathWorkspace(const Model<S>& model, int capacity)
      : active(checked_capacity(capacity)),
        body_force_G(static_cast<std::size_t>(model.num_bodies()), Force<S>::Zero()),
        body_touched(static_cast<std::size_t>(model.num_bodies()), 0),
        tree(static_cast<std::size_t>(model.num_bodies())) {
    for (int i = 1; i < model.num_bodies(); ++i) {
      const Joint<S>& joint = model.joints()[static_cast<std::size_t>(i)];
      tree[static_cast<std::size_t>(i)] = TreeLink{model.body(i).parent, joint.q_index(), joint.dof()};
    }
  }

  int capacity() const { return static_cast<int>(active.size()); }
  bool fits(const GeometryPath& path) const {
    return path.points.size() + 2 * path.wraps.size() <= active.size();
  }

  /// Inserts `point` before position `at` of the current path (0 ≤ at ≤ num_active), shifting the
  /// later points: for the wrap layer. @throws std::invalid_argument beyond the capacity.
  void insert(int at, const ActivePoint<S>& point) {
    require(num_active < capacity(), "PathWorkspace::insert: the workspace holds ", capacity(), " points");
    require(at >= 0 && at <= num_active, "PathWorkspace::insert: position ", at, " not in [0, ", num_active, "]");
    for (int i = num_active; i > at; --i) active[static_cast<std::size_t>(i)] = active[static_cast<std::size_t>(i - 1)];
    active[static_cast<std::size_t>(at)] = point;
    ++num_active;
  }

  static std::size_t checked_capacity(int capacity) {
    require(capacity >= 0, "PathWorkspace: negative capacity ", capacity);
    return static_cast<std::size_t>(capacity);
  }

  std::vector<ActivePoint<S>> active;  ///< the current path is active[0, num_active)
  int num_active = 0;
  S length = S(0);  ///< L (m) of the last compute_path

  // add_generalized_force: the point forces summed per body as spatial forces in ground about the
  // ground origin (moment, force), and which bodies hold one.
  std::vector<Force<S>> body_force_G;
  std::vector<unsigned char> body_touched;
  /// Each body's parent and its joint's first coordinate and dof count, copied from the model so that
  /// the sweep reads a few bytes per body rather than the model's joints and bodies.
  struct TreeLink {
    int parent = -1;
    int first = 0;
    int dof = 0;
  };
  std::vector<TreeLink> tree;
};

namespace detail {

/// f(x) and f'(x) of a double function as scalars of S, to first order in x's derivatives:
/// f(x) = f(x₀) + f'(x₀)(x − x₀), f'(x) = f'(x₀) + f''(x₀)(x − x₀), with x₀ the value of x (the
/// difference is exactly zero for double and float, so these are the double values rounded to S).
template <class S> void lift_function(const CoordinateFunction<double>& f, const S& x, S& value, S& first) {
  const double x0 = scalar_value(x);
  const FunctionValue<double> v = f.evaluate(x0);
  const S dx = x - S(x0);
  value = S(v.value) + S(v.first) * dx;
  first = S(v.first) + S(v.second) * dx;
}

/// A moving point's location at the coordinate clamped to its range, and the location's derivative
/// at the unclamped coordinate (OpenSim's MovingPathPoint, docs/muscles.md#moving-points).
template <class S, class Q>
void moving_point_location(const Model<S>& model, const PathPoint& point, const Eigen::MatrixBase<Q>& q,
                           Vector3<S>& p_BoP_B, Vector3<S>& dp_dq_B) {
  S qc = S(0), clamped = S(0);
  bool inside = true;
  if (point.coordinate >= 0) {
    qc = S(q(point.coordinate));
    const Coordinate<S>& c = model.coordinate(point.coordinate);
    const double v = scalar_value(qc);
    inside = v >= scalar_value(c.range_min) && v <= scalar_value(c.range_max);
    clamped = inside ? qc : v < scalar_value(c.range_min) ? S(c.range_min) : S(c.range_max);
  }
  for (int k = 0; k < 3; ++k) {
    const CoordinateFunction<double>& f = point.location[static_cast<std::size_t>(k)];
    S value, first;
    lift_function(f, clamped, value, first);
    p_BoP_B(k) = value;
    if (!inside) lift_function(f, qc, value, first);  // the derivative at the unclamped q
    dp_dq_B(k) = point.coordinate >= 0 ? first : S(0);
  }
}

}  // namespace detail

/// The active points of `path` at q, in path order, with their locations and ground positions
/// (no segments yet). Conditional points test the raw q_c (docs/muscles.md#conditional-points).
/// Call forward_kinematics(model, data, q) first.
/// @throws std::invalid_argument if the workspace is too small for the path.
template <class S, class Q>
void select_active_points(const Model<S>& model, const Data<S>& data, const GeometryPath& path,
                          const Eigen::MatrixBase<Q>& q, PathWorkspace<S>& ws) {
  require(ws.fits(path), "muscle path: the workspace holds ", ws.capacity(), " points, the path needs ",
          path.points.size() + 2 * path.wraps.size());
  ws.num_active = 0;
  for (std::size_t i = 0; i < path.points.size(); ++i) {
    const PathPoint& pp = path.points[i];
    if (pp.kind == PathPointKind::Conditional) {
      if (pp.coordinate < 0) continue;
      const double qc = scalar_value(q(pp.coordinate));
      if (!(qc >= pp.range_min - kConditionalRangeTolerance && qc <= pp.range_max + kConditionalRangeTolerance))
        continue;
    }
    ActivePoint<S>& a = ws.active[static_cast<std::size_t>(ws.num_active++)];
    a.point = static_cast<int>(i);
    a.wrap = -1;
    a.body = pp.body;
    a.arc_length_to_next = S(-1);
    if (pp.kind == PathPointKind::Moving) {
      a.coordinate = pp.coordinate;
      detail::moving_point_location(model, pp, q, a.p_BoP_B, a.dp_dq_B);
    } else {
      a.coordinate = -1;
      for (int k = 0; k < 3; ++k) a.p_BoP_B(k) = S(pp.p_BoP_B(k));
      a.dp_dq_B.setZero();
    }
    a.p_GoP_G = data.X_GB[static_cast<std::size_t>(a.body)].apply(a.p_BoP_B);
  }
}

/// Wraps of the path. Wrapping is not implemented in this layer yet: a path with a PathWrap is
/// refused, naming the wrap object, rather than measured as if it did not wrap.
/// @throws std::invalid_argument if `path` has a wrap.
template <class S> void apply_path_wraps(const GeometryPath& path, PathWorkspace<S>& ws) {
  (void)ws;
  if (!path.wraps.empty())
    throw std::invalid_argument("muscle path: wrapping (wrap object '" + path.wraps.front().wrap_object_name +
                                "') is not supported yet");
}

/// Lengths and directions of the current path's segments, and L = Σ lengths (arc lengths where a
/// wrap set one). @throws std::invalid_argument if fewer than two points are active.
template <class S> S measure_segments(PathWorkspace<S>& ws) {
  using std::sqrt;
  require(ws.num_active >= 2, "muscle path: ", ws.num_active, " active point(s), a path needs at least 2");
  S length = S(0);
  for (int i = 0; i + 1 < ws.num_active; ++i) {
    ActivePoint<S>& a = ws.active[static_cast<std::size_t>(i)];
    const Vector3<S> d = ws.active[static_cast<std::size_t>(i + 1)].p_GoP_G - a.p_GoP_G;
    a.segment_length = sqrt(d.squaredNorm());
    a.e_G = d / a.segment_length;
    length += scalar_value(a.arc_length_to_next) >= 0.0 ? a.arc_length_to_next : a.segment_length;
  }
  ActivePoint<S>& last = ws.active[static_cast<std::size_t>(ws.num_active - 1)];
  last.segment_length = S(0);
  last.e_G.setZero();
  ws.length = length;
  return length;
}

/// The current path at q and its length L (m): select_active_points, apply_path_wraps,
/// measure_segments. Call forward_kinematics(model, data, q) first.
template <class S, class Q>
S compute_path(const Model<S>& model, const Data<S>& data, const GeometryPath& path, const Eigen::MatrixBase<Q>& q,
               PathWorkspace<S>& ws) {
  select_active_points(model, data, path, q, ws);
  apply_path_wraps(path, ws);
  return measure_segments(ws);
}

/// The velocity in ground (m/s) of active point `a` at speeds u: that of the body-fixed point plus,
/// for a moving point, R_GB ∂p/∂q_c u_c. Needs forward_kinematics(model, data, q, u).
template <class S, class U>
Vector3<S> active_point_velocity(const Data<S>& data, const ActivePoint<S>& a, const Eigen::MatrixBase<U>& u) {
  const std::size_t b = static_cast<std::size_t>(a.body);
  const Motion<S>& v = data.v[b];
  Vector3<S> v_B = v.template tail<3>() + cross(v.template head<3>(), a.p_BoP_B);
  if (a.coordinate >= 0) v_B += a.dp_dq_B * S(u(a.coordinate));
  return data.X_GB[b].R * v_B;
}

/// L̇ (m/s) = Σ over segments of (v_next − v_this)·e, an arc segment counting 0 (both its points are
/// fixed in the wrap body). Call forward_kinematics(model, data, q, u) and compute_path at that q first.
template <class S, class U>
S lengthening_speed(const Model<S>& model, const Data<S>& data, const PathWorkspace<S>& ws,
                    const Eigen::MatrixBase<U>& u) {
  model.check_coordinates(u, "lengthening_speed", "u");
  S speed = S(0);
  if (ws.num_active < 2) return speed;
  Vector3<S> v_this = active_point_velocity(data, ws.active[0], u);
  for (int i = 0; i + 1 < ws.num_active; ++i) {
    const ActivePoint<S>& a = ws.active[static_cast<std::size_t>(i)];
    const Vector3<S> v_next = active_point_velocity(data, ws.active[static_cast<std::size_t>(i + 1)], u);
    if (scalar_value(a.arc_length_to_next) < 0.0) speed += (v_next - v_this).dot(a.e_G);
    v_this = v_next;
  }
  return speed;
}

/// Where a path's generalized force can be nonzero, fixed by the bodies its points can ever be on
/// (every point, conditional or not, and every wrap object's body) and its moving points'
/// coordinates (`path_support`). With it, add_generalized_force visits only `bodies` instead of
/// every body up to the deepest loaded one, and a caller that keeps g dense needs to clear and read
/// only `mobilities`.
struct PathSupport {
  /// The bodies the sweep can reach, deepest index first: every ancestor of the candidate bodies
  /// down to their lowest common ancestor, which is included (the sweep stops there), or to the root
  /// when a candidate is ground. Ground itself is never listed.
  std::vector<int> bodies;
  /// The mobilities g can be nonzero on, ascending: the joints of `bodies` but the common ancestor
  /// (all of them when a candidate is ground), and the moving points' coordinates.
  std::vector<int> mobilities;
};

/// The support of a path whose points can be on `bodies` (model body indices, ground = 0, any order,
/// repeats allowed) and whose moving points have the coordinates `coordinates` (mobility indices).
/// @throws std::invalid_argument for a body or coordinate out of range.
template <class S>
PathSupport path_support(const Model<S>& model, const std::vector<int>& bodies, const std::vector<int>& coordinates) {
  const int nb = model.num_bodies();
  std::vector<unsigned char> candidate(static_cast<std::size_t>(nb), 0), reached(static_cast<std::size_t>(nb), 0);
  bool ground = false;
  for (int b : bodies) {
    require(b >= 0 && b < nb, "path_support: body index ", b, " not in [0, ", nb, ")");
    ground = ground || b == 0;
    candidate[static_cast<std::size_t>(b)] = 1;
  }
  // The lowest common ancestor: the deepest body that is an ancestor-or-self of every candidate.
  // Bodies are numbered parents first, so count for each body how many candidates lie in its subtree.
  std::vector<int> below(static_cast<std::size_t>(nb), 0);
  int count = 0;
  for (int b = 0; b < nb; ++b) count += candidate[static_cast<std::size_t>(b)];
  for (int b = nb - 1; b > 0; --b) {
    below[static_cast<std::size_t>(b)] += candidate[static_cast<std::size_t>(b)];
    below[static_cast<std::size_t>(model.body(b).parent)] += below[static_cast<std::size_t>(b)];
  }
  int lca = 0;
  if (!ground && count > 0)
    for (int b = nb - 1; b > 0; --b)
      if (below[static_cast<std::size_t>(b)] == count) {
        lca = b;
        break;
      }
  for (int b = 1; b < nb; ++b) {
    if (!candidate[static_cast<std::size_t>(b)]) continue;
    for (int i = b; i > 0 && !reached[static_cast<std::size_t>(i)]; i = model.body(i).parent) {
      reached[static_cast<std::size_t>(i)] = 1;
      if (i == lca) break;
    }
  }
  PathSupport out;
  std::vector<unsigned char> mobility(static_cast<std::size_t>(model.nv()), 0);
  for (int b = nb - 1; b > 0; --b) {
    if (!reached[static_cast<std::size_t>(b)]) continue;
    out.bodies.push_back(b);
    if (b == lca) continue;
    const Joint<S>& joint = model.joints()[static_cast<std::size_t>(b)];
    for (int k = 0; k < joint.dof(); ++k) mobility[static_cast<std::size_t>(joint.q_index() + k)] = 1;
  }
  for (int c : coordinates) {
    require(c >= 0 && c < model.nv(), "path_support: coordinate index ", c, " not in [0, ", model.nv(), ")");
    mobility[static_cast<std::size_t>(c)] = 1;
  }
  for (int v = 0; v < model.nv(); ++v)
    if (mobility[static_cast<std::size_t>(v)]) out.mobilities.push_back(v);
  return out;
}

namespace detail {

/// add_generalized_force's sweep over the bodies `visit(step)` presents in descending index order
/// (each body whose joint can be reached at least once; see below).
template <class S, class D, class Visit>
void add_generalized_force(const Model<S>& model, const Data<S>& data, PathWorkspace<S>& ws, const S& tension,
                           const Eigen::MatrixBase<D>& tau_out, Visit&& visit) {
  D& tau = stance::detail::writable(tau_out);
  require(tau.size() == model.nv(), "add_generalized_force: tau has size ", tau.size(), ", expected ", model.nv());
  require(ws.tree.size() == static_cast<std::size_t>(model.num_bodies()), "add_generalized_force: the workspace is for a model of ",
          ws.tree.size(), " bodies, this one has ", model.num_bodies());
  int deepest = 0, pending = 0;
  bool ground_loaded = false;
  auto add_point_force = [&](const ActivePoint<S>& a, const Vector3<S>& F_G) {
    if (a.coordinate >= 0)
      tau(a.coordinate) += (data.X_GB[static_cast<std::size_t>(a.body)].R * a.dp_dq_B).dot(F_G);
    if (a.body == 0) {
      ground_loaded = true;
      return;
    }
    const std::size_t b = static_cast<std::size_t>(a.body);
    ws.body_force_G[b].template head<3>() += cross(a.p_GoP_G, F_G);
    ws.body_force_G[b].template tail<3>() += F_G;
    if (!ws.body_touched[b]) {
      ws.body_touched[b] = 1;
      ++pending;
    }
    deepest = a.body > deepest ? a.body : deepest;
  };
  for (int i = 0; i + 1 < ws.num_active; ++i) {
    const ActivePoint<S>& a = ws.active[static_cast<std::size_t>(i)];
    const ActivePoint<S>& b = ws.active[static_cast<std::size_t>(i + 1)];
    if (a.body == b.body) continue;
    const Vector3<S> F_G = tension * a.e_G;
    add_point_force(a, F_G);
    add_point_force(b, -F_G);
  }
  // One body of the sweep; false when the sweep is done.
  auto step = [&](int i) -> bool {
    const std::size_t b = static_cast<std::size_t>(i);
    if (!ws.body_touched[b]) return true;
    if (pending == 1 && !ground_loaded) {  // every force is in this body: their wrench is zero
      ws.body_force_G[b].setZero();
      ws.body_touched[b] = 0;
      return false;
    }
    const typename PathWorkspace<S>::TreeLink& link = ws.tree[b];
    // In body axes about the body origin, where the joint's motion subspace is stored: n_Bo = n_Go −
    // p × F, then both rotated, and dotted with each column. Written out in scalars: Eigen's packed
    // forms read pairs of values just stored one by one, which misses store forwarding.
    const Force<S>& f = ws.body_force_G[b];
    const Transform<S>& X = data.X_GB[b];
    const S nx = f(0) - (X.p(1) * f(5) - X.p(2) * f(4));
    const S ny = f(1) - (X.p(2) * f(3) - X.p(0) * f(5));
    const S nz = f(2) - (X.p(0) * f(4) - X.p(1) * f(3));
    S f_B[6];
    for (int r = 0; r < 3; ++r) {
      f_B[r] = X.R(0, r) * nx + X.R(1, r) * ny + X.R(2, r) * nz;
      f_B[3 + r] = X.R(0, r) * f(3) + X.R(1, r) * f(4) + X.R(2, r) * f(5);
    }
    const Matrix6<S>& S_J = data.S_J[b];
    for (int k = 0; k < link.dof; ++k) {
      S sum = S_J(0, k) * f_B[0];
      for (int r = 1; r < 6; ++r) sum += S_J(r, k) * f_B[r];
      tau(link.first + k) += sum;
    }
    const int parent = link.parent;
    if (parent > 0) {
      const std::size_t p = static_cast<std::size_t>(parent);
      ws.body_force_G[p] += ws.body_force_G[b];
      if (ws.body_touched[p]) --pending;
      ws.body_touched[p] = 1;
    } else {
      --pending;
    }
    ws.body_force_G[b].setZero();
    ws.body_touched[b] = 0;
    return true;
  };
  visit(deepest, step);
}

}  // namespace detail

/// τ += T·g(q): the generalized force on every mobility of tension T (N) along the current path
/// (docs/muscles.md#force). For each segment between points on different bodies, +T e at its first
/// point and −T e at its second (held fixed in their bodies), and for a moving point of such a pair
/// (R_GB ∂p/∂q_c)·(±T e) on its coordinate's mobility; segments within one body exert nothing.
/// The point forces are summed per body and mapped to mobilities by one leaf-to-root sweep (Jᵀ).
/// Each pair is equal, opposite and collinear, so the forces of the whole path have zero net wrench:
/// once the sweep has gathered them all in one body (the lowest common ancestor of the loaded
/// bodies) the rest of the sweep would add exact zeros (up to rounding), and it stops there unless a
/// point is on ground, whose share the tree does not see. Call compute_path first; data must hold
/// the kinematics at the same q. Writes only the mobilities of the path's `path_support`.
template <class S, class D>
void add_generalized_force(const Model<S>& model, const Data<S>& data, PathWorkspace<S>& ws, const S& tension,
                           const Eigen::MatrixBase<D>& tau_out) {
  // Parents come before children: a backward sweep sees each body after its whole subtree.
  detail::add_generalized_force(model, data, ws, tension, tau_out, [](int deepest, auto&& step) {
    for (int i = deepest; i > 0; --i)
      if (!step(i)) break;
  });
}

/// The same τ, bit for bit, with the sweep over `support.bodies` (path_support of this path) only.
template <class S, class D>
void add_generalized_force(const Model<S>& model, const Data<S>& data, PathWorkspace<S>& ws, const S& tension,
                           const Eigen::MatrixBase<D>& tau_out, const PathSupport& support) {
  // The bodies the full sweep would process are among support.bodies, in the same order.
  detail::add_generalized_force(model, data, ws, tension, tau_out, [&support](int, auto&& step) {
    for (int b : support.bodies)
      if (!step(b)) break;
  });
}

/// A coordinate coupler with its coordinates as indices into a model (`resolve_couplers`).
struct CouplerIndices {
  int dependent = -1;
  int independent = -1;
  CoordinateFunction<double> function;
};

/// The couplers' coordinates looked up in `model`.
/// @throws std::invalid_argument naming the coupler and the coordinate the model lacks.
template <class S> std::vector<CouplerIndices> resolve_couplers(const Model<S>& model, const std::vector<CoordinateCoupler>& couplers) {
  std::vector<CouplerIndices> out;
  out.reserve(couplers.size());
  for (const CoordinateCoupler& c : couplers) {
    require(model.has_coordinate(c.dependent), "coupler '", c.name, "': unknown coordinate '", c.dependent, "'");
    require(model.has_coordinate(c.independent), "coupler '", c.name, "': unknown coordinate '", c.independent, "'");
    out.push_back(CouplerIndices{model.coordinate_index(c.dependent), model.coordinate_index(c.independent), c.function});
  }
  return out;
}

/// c_k: the speeds when u_k = 1, every other independent speed is 0 and the couplers hold
/// (u_dep = f'(q_ind) u_ind, followed through chains of couplers), OpenSim's coupling vector with
/// the locks' speeds 0 (MuscleAnalysis, docs/muscles.md#moment-arms). Writes every entry of `c`.
template <class Q, class D>
void coupling_vector(const std::vector<CouplerIndices>& couplers, const Eigen::MatrixBase<Q>& q, int k,
                     const Eigen::MatrixBase<D>& c_out) {
  using S = typename D::Scalar;
  D& c = stance::detail::writable(c_out);
  require(k >= 0 && k < c.size(), "coupling_vector: coordinate index ", k, " out of range [0, ", c.size(), ")");
  c.setZero();
  c(k) = S(1);
  // Each pass settles one more link of a chain; a chain is at most as long as the coupler list.
  for (std::size_t pass = 0; pass < couplers.size(); ++pass)
    for (const CouplerIndices& cp : couplers) {
      if (cp.dependent == k) continue;
      S value, first;
      detail::lift_function(cp.function, S(q(cp.independent)), value, first);
      c(cp.dependent) = first * c(cp.independent);
    }
}

/// r_k = c_kᵀ g (m, or dimensionless for a translational coordinate): the moment arm of the path
/// about coordinate k, g the unit-tension generalized force (add_generalized_force with T = 1);
/// `c_work` (nq entries) receives c_k.
template <class Q, class G, class D>
typename D::Scalar moment_arm(const std::vector<CouplerIndices>& couplers, const Eigen::MatrixBase<Q>& q,
                              const Eigen::MatrixBase<G>& g, int k, const Eigen::MatrixBase<D>& c_work) {
  coupling_vector(couplers, q, k, c_work);
  return c_work.dot(g);
}

}  // namespace stance::muscle
