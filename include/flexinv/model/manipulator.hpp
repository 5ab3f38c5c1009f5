#pragma once
/// \file model/manipulator.hpp
/// The N-link planar flexible manipulator of De Luca, Panzieri & Ulivi,
/// section 2, built from physical link data: each link rigid or a uniform
/// Euler–Bernoulli beam with its own number of assumed modes (clamped at its
/// base joint, model/beam.hpp), hub (rotor) inertias and masses at the joints,
/// a payload at the tip. q = (θ1 … θN, δ of link 1, …, δ of link N).
///
/// Kinematics (Assumptions 1–2): link i's frame sits at its base o_i with
/// absolute angle α_i = α_{i−1} + w'_{i−1}(ℓ_{i−1}) + θ_i; a point x of link i
/// is at o_i + R(α_i) (x, w_i(x)), w_i(x) = Σ_j φ_ij(x) δ_ij (eq. (1)), and
/// o_{i+1} = o_i + R(α_i) (ℓ_i, w_i(ℓ_i)). B(q) is the exact inertia of this
/// kinematics (T = ½ ∫ γ |ṗ|² dx + hubs + payload), assembled from the link
/// integrals ∫γ, ∫γx, ∫γx², ∫γφ, ∫γxφ, ∫γφφᵀ; K = blockdiag ∫EI φ''φ''ᵀ;
/// c(q, q̇) from the Euler–Lagrange equations of this kinematics (eq. (2)):
/// by a Newton–Euler-like recursion over the links (recursive_forces_t, full
/// B) or from the kinetic-energy recursion (kinetic_energy_t, B(θ, 0)), and
/// equal to the Christoffel-symbol form of B (tested); y = θ + Φ_e δ with
/// Φ_e = blockdiag φ_ij(ℓ_i)/ℓ_i (eqs. (3)–(4)); G = [I; 0].

#include "flexinv/common.hpp"
#include "flexinv/error.hpp"
#include "flexinv/model/beam.hpp"
#include "flexinv/model/detail/christoffel.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace flexinv::model {

/// One link of the planar chain.
struct LinkParameters {
  double length = 1.0;             ///< ℓ_i (m), > 0
  double mass = 1.0;               ///< link mass (kg), > 0, uniform along the link (γ = mass/ℓ)
  bool flexible = false;           ///< rigid (false) or an Euler–Bernoulli beam (true)
  int modes = 0;                   ///< assumed modes N_ei: >= 1 if flexible, 0 if rigid
  double flexural_rigidity = 0.0;  ///< EI (N m²), > 0 if flexible
  VectorXd damping_ratio;          ///< ζ_ij per mode (empty = undamped): D_jj = 2 ζ_j ω_j γ_i
  double hub_inertia = 0.0;        ///< rotor/hub at the link's base, turning with the link (kg m²)
  double hub_mass = 0.0;           ///< hub mass at the link's base joint (kg), carried by the previous link
};

/// Which assumed modes a flexible link uses.
enum class ModeShapes {
  clamped_free,  ///< clamped-free beam modes (Piazzi & Visioli, eq. (3))
  tip_mass,      ///< clamped with the next hub (or, for the last link, the payload) as tip mass
};

/// Physical data of the whole arm. Invariant after validate(): at least one
/// link, every entry finite and in range.
struct ManipulatorParameters {
  std::vector<LinkParameters> links;             ///< base to tip
  double payload_mass = 0.0;                     ///< point mass at the last link's tip (kg)
  double payload_inertia = 0.0;                  ///< its rotary inertia (kg m²)
  InertiaForm inertia_form = InertiaForm::full;  ///< full B(q) (default) or B(θ, 0) (Assumption 3)
  ModeShapes mode_shapes = ModeShapes::clamped_free;  ///< assumed modes of flexible links

  /// Throws InvalidArgument / DimensionError naming the first bad entry.
  void validate() const {
    using flexinv::detail::require;
    require(!links.empty(), "manipulator: links is empty; give at least one link");
    require(links.size() <= 100, "manipulator: ", links.size(), " links; at most 100 (B(q) grows as the square)");
    for (std::size_t i = 0; i < links.size(); ++i) {
      const LinkParameters& l = links[i];
      const std::string at = flexinv::detail::message("manipulator links[", i, "].");
      flexinv::detail::require_positive((at + "length (m)").c_str(), l.length);
      flexinv::detail::require_positive((at + "mass (kg)").c_str(), l.mass);
      require(std::isfinite(l.hub_inertia) && l.hub_inertia >= 0, at,
              "hub_inertia (kg m^2) must be >= 0 (got ", l.hub_inertia, ")");
      require(std::isfinite(l.hub_mass) && l.hub_mass >= 0, at, "hub_mass (kg) must be >= 0 (got ",
              l.hub_mass, ")");
      if (l.flexible) {
        require(l.modes >= 1 && l.modes <= 50, at, "modes must be in [1, 50] for a flexible link (got ", l.modes,
                "); give the number of assumed modes or set flexible = false");
        flexinv::detail::require_positive((at + "flexural_rigidity EI (N m^2)").c_str(),
                                          l.flexural_rigidity);
        if (l.damping_ratio.size() != 0)
          flexinv::detail::require_size((at + "damping_ratio").c_str(), l.damping_ratio.size(),
                                        l.modes, "one ratio per mode, or leave it empty");
        for (Eigen::Index j = 0; j < l.damping_ratio.size(); ++j)
          require(std::isfinite(l.damping_ratio(j)) && l.damping_ratio(j) >= 0, at,
                  "damping_ratio[", j, "] must be >= 0 (got ", l.damping_ratio(j), ")");
      } else {
        require(l.modes == 0, at, "modes must be 0 for a rigid link (got ", l.modes,
                "); set flexible = true to give it modes");
      }
    }
    require(std::isfinite(payload_mass) && payload_mass >= 0,
            "manipulator payload_mass (kg) must be >= 0 (got ", payload_mass, ")");
    require(std::isfinite(payload_inertia) && payload_inertia >= 0,
            "manipulator payload_inertia (kg m^2) must be >= 0 (got ", payload_inertia, ")");
  }
};

namespace detail {

/// Gauss–Legendre nodes and weights on [0, 1] (n points, Newton on P_n).
inline void gauss_legendre01(int n, VectorXd& x, VectorXd& w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x(i) = 0.5 * (1.0 - z);
    w(i) = 1.0 / ((1.0 - z * z) * dp * dp);
  }
}

}  // namespace detail

/// The N-link planar flexible manipulator (see the file comment). Invariant:
/// parameters() passed validate(); the per-link integrals are those of the
/// chosen mode shapes, computed once at construction.
class Manipulator : public detail::LagrangianModel<Manipulator> {
 public:
  /// Link integrals and maps of one link (constant; computed at construction).
  struct LinkData {
    int offset = 0;    ///< index of the link's first δ in q
    int modes = 0;     ///< N_ei
    double length = 0, mass = 0;
    double s1 = 0;     ///< ∫γ x dx
    double s2 = 0;     ///< ∫γ x² dx
    VectorXd v;        ///< ∫γ φ_j dx
    VectorXd xv;       ///< ∫γ x φ_j dx
    MatrixXd mphi;     ///< ∫γ φ_j φ_k dx
    MatrixXd k;        ///< ∫EI φ_j'' φ_k'' dx
    VectorXd d;        ///< modal damping 2 ζ_j ω_j γ
    VectorXd tip;      ///< φ_j(ℓ)
    VectorXd tip_slope;  ///< φ_j'(ℓ)
    VectorXd omega;    ///< ω_j of the link's beam modes (rad/s)
    double hub_inertia = 0, hub_mass = 0;
  };

  /// Validates `p` and computes the link integrals (throws on bad parameters).
  explicit Manipulator(ManipulatorParameters p) : p_(std::move(p)) {
    p_.validate();
    const int nl = static_cast<int>(p_.links.size());
    int offset = nl;
    for (int i = 0; i < nl; ++i) {
      const LinkParameters& l = p_.links[static_cast<std::size_t>(i)];
      LinkData d;
      d.offset = offset;
      d.modes = l.flexible ? l.modes : 0;
      d.length = l.length;
      d.mass = l.mass;
      d.s1 = l.mass * l.length / 2;
      d.s2 = l.mass * l.length * l.length / 3;
      d.hub_inertia = l.hub_inertia;
      d.hub_mass = l.hub_mass;
      if (d.modes > 0) fill_modes(i, d);
      offset += d.modes;
      links_.push_back(std::move(d));
    }
    dofs_ = offset;
  }

  int joints() const override { return static_cast<int>(links_.size()); }
  int deformations() const override { return dofs_ - joints(); }

  /// The physical data this model was built from.
  const ManipulatorParameters& parameters() const { return p_; }
  /// Link integrals of link i (0-based).
  const LinkData& link(int i) const {
    flexinv::detail::require(i >= 0 && i < joints(), "Manipulator::link: index must be in [0, ",
                             joints(), ") (got ", i, ")");
    return links_[static_cast<std::size_t>(i)];
  }

  /// B(q) on any Scalar (doubles, duals); see the file comment.
  template <class S>
  Matrix<S> inertia_t(const Vector<S>& q_in) const {
    using std::cos, std::sin;
    const int n = dofs_;
    Vector<S> q = q_in;
    if (p_.inertia_form == InertiaForm::undeformed)
      for (int i = joints(); i < n; ++i) q(i) = S(0.0);
    Matrix<S> b = Matrix<S>::Zero(n, n);
    Matrix<S> jo = Matrix<S>::Zero(2, n);   // Jacobian of o_i
    Matrix<S> ja = Matrix<S>::Zero(1, n);   // Jacobian of α_i (constant entries)
    S alpha = S(0.0);
    for (int i = 0; i < joints(); ++i) {
      const LinkData& l = links_[static_cast<std::size_t>(i)];
      alpha += q(i);
      ja(0, i) += S(1.0);
      // hub of joint i at o_i, turning with link i
      b += jo.transpose() * jo * S(l.hub_mass) + ja.transpose() * ja * S(l.hub_inertia);
      Matrix<S> r(2, 2);
      const S c = cos(alpha), s = sin(alpha);
      r << c, -s, s, c;
      // ∫γ u dx with u = (−w, x), and ∫γ w² dx
      S vd = S(0.0), wmw = S(0.0), wtip = S(0.0);
      for (int j = 0; j < l.modes; ++j) {
        const S dj = q(l.offset + j);
        vd += dj * l.v(j);
        wtip += dj * l.tip(j);
        for (int k = 0; k < l.modes; ++k) wmw += dj * q(l.offset + k) * l.mphi(j, k);
      }
      Matrix<S> su(2, 1);
      su << -vd, S(l.s1);
      const Matrix<S> rsu = r * su;
      const Matrix<S> r2 = r.col(1);
      // rigid-body and rotation terms
      b += jo.transpose() * jo * S(l.mass);
      const Matrix<S> cross = jo.transpose() * rsu * ja;
      b += cross + cross.transpose();
      b += ja.transpose() * ja * (S(l.s2) + wmw);
      if (l.modes > 0) {
        const int o = l.offset, m = l.modes;
        Matrix<S> vrow(1, m), xvrow(1, m), mphi(m, m);
        for (int j = 0; j < m; ++j) {
          vrow(0, j) = S(l.v(j));
          xvrow(0, j) = S(l.xv(j));
          for (int k = 0; k < m; ++k) mphi(j, k) = S(l.mphi(j, k));
        }
        const Matrix<S> c1 = jo.transpose() * r2 * vrow + ja.transpose() * xvrow;  // n × m
        b.middleCols(o, m) += c1;
        b.middleRows(o, m) += c1.transpose();
        b.block(o, o, m, m) += mphi;
      }
      // advance to the tip: o_{i+1} = o_i + R (ℓ, w(ℓ)), α += w'(ℓ)
      Matrix<S> ut(2, 1);
      ut << -wtip, S(l.length);
      jo += r * ut * ja;
      for (int j = 0; j < l.modes; ++j) {
        jo.col(l.offset + j) += r2 * S(l.tip(j));
        alpha += q(l.offset + j) * l.tip_slope(j);
        ja(0, l.offset + j) += S(l.tip_slope(j));
      }
    }
    b += jo.transpose() * jo * S(p_.payload_mass) + ja.transpose() * ja * S(p_.payload_inertia);
    return b;
  }

  /// Kinetic energy T(q, q̇) = ½ q̇ᵀ B(q) q̇ on any Scalar, by a forward
  /// recursion over the links in O(Σ modes²) operations (no matrix is
  /// formed): link i's base velocity v = R(α_i)ᵀ ȯ_i, and
  /// 2 T_i = m |v|² + α̇² (s2 + δᵀM_φδ) + δ̇ᵀM_φδ̇ + 2 α̇ (s1 v_y − v_x ∫γw) + 2 v_y ∫γẇ
  /// + 2 α̇ ∫γxẇ, then ȯ_{i+1} = ȯ_i + R (−α̇ w(ℓ), α̇ ℓ + ẇ(ℓ)), α̇ += ẇ'(ℓ).
  /// The Euler–Lagrange forces (bias_t) are taken from it.
  template <class S>
  S kinetic_energy_t(const Vector<S>& q, const Vector<S>& qd) const {
    using std::cos, std::sin;
    const bool deformed = p_.inertia_form == InertiaForm::full;
    S t2 = S(0.0);  // 2 T
    S alpha = S(0.0), alpha_dot = S(0.0), ox = S(0.0), oy = S(0.0);  // ȯ = (ox, oy)
    for (int i = 0; i < joints(); ++i) {
      const LinkData& l = links_[static_cast<std::size_t>(i)];
      alpha += q(i);
      alpha_dot += qd(i);
      t2 += S(l.hub_mass) * (ox * ox + oy * oy) + S(l.hub_inertia) * alpha_dot * alpha_dot;
      const S c = cos(alpha), s = sin(alpha);
      const S vx = c * ox + s * oy, vy = c * oy - s * ox;
      S vd = S(0.0), vdd = S(0.0), xvdd = S(0.0), wmw = S(0.0), wdmwd = S(0.0);
      S wtip = S(0.0), wtip_dot = S(0.0), slope = S(0.0), slope_dot = S(0.0);
      for (int j = 0; j < l.modes; ++j) {
        const int a = l.offset + j;
        const S dj = deformed ? q(a) : S(0.0);
        const S ddj = qd(a);
        vd += dj * l.v(j);
        vdd += ddj * l.v(j);
        xvdd += ddj * l.xv(j);
        wtip += dj * l.tip(j);
        wtip_dot += ddj * l.tip(j);
        slope += dj * l.tip_slope(j);
        slope_dot += ddj * l.tip_slope(j);
        S mq = S(0.0), mqd = S(0.0);
        for (int k = 0; k < l.modes; ++k) {
          const int b = l.offset + k;
          if (deformed) mq += l.mphi(j, k) * q(b);
          mqd += l.mphi(j, k) * qd(b);
        }
        wmw += dj * mq;
        wdmwd += ddj * mqd;
      }
      t2 += S(l.mass) * (vx * vx + vy * vy) + alpha_dot * alpha_dot * (S(l.s2) + wmw) + wdmwd +
            2.0 * alpha_dot * (S(l.s1) * vy - vx * vd) + 2.0 * vy * vdd + 2.0 * alpha_dot * xvdd;
      const S lx = -(alpha_dot * wtip), ly = alpha_dot * l.length + wtip_dot;
      ox += c * lx - s * ly;
      oy += s * lx + c * ly;
      alpha += slope;
      alpha_dot += slope_dot;
    }
    t2 += S(p_.payload_mass) * (ox * ox + oy * oy) + S(p_.payload_inertia) * alpha_dot * alpha_dot;
    return 0.5 * t2;
  }

  /// B(q) q̈ + c(q, q̇) on any Scalar by a recursion over the links (the
  /// virtual-work form of the Euler–Lagrange equations, F_j = Σ ∫ ∂p/∂q_j · p̈ dm
  /// + Σ J α̈ ∂α/∂q_j, in the manner of Newton–Euler): a forward pass gives each
  /// link's frame acceleration and, from the link integrals, its resultant force
  /// f_i = ∫γ p̈ and moment m_i = ∫γ (p − o_i) × p̈ about its base and its modal
  /// forces ∫γ R(0, φ_k) · p̈; a backward pass accumulates the forces and
  /// moments beyond each joint. O(Σ modes²) operations, no matrix formed.
  /// Only for InertiaForm::full (B(θ, 0) is not the inertia of any
  /// kinematics, so the identity does not hold; forces_t then uses the energy).
  template <class S>
  Vector<S> recursive_forces_t(const Vector<S>& q, const Vector<S>& qd,
                               const Vector<S>& qdd) const {
    Vector<S> f(dofs_);
    recursive_forces_into(q, qd, qdd, f);
    return f;
  }
  /// recursive_forces_t written into f (resized to dofs(); no allocation
  /// once f has that size).
  template <class S>
  void recursive_forces_into(const Vector<S>& q, const Vector<S>& qd, const Vector<S>& qdd,
                             Vector<S>& f) const {
    using std::cos, std::sin;
    const int nl = joints();
    // Everything in link frames (no absolute angle): frame i turns by
    // β_i = w'_{i−1}(ℓ) + θ_i from the previous link's tip frame.
    struct Frame {
      S cb, sb;    // cos, sin β_i
      S fx, fy, m;  // resultant force (link frame) and moment about o_i
      S wt;        // w_i(ℓ_i)
    };
    thread_local std::vector<Frame> fr;  // reused: no allocation per call once grown
    fr.resize(static_cast<std::size_t>(nl));
    f.resize(dofs_);
    S ad = S(0.0), add = S(0.0), st_prev = S(0.0);
    S px = S(0.0), py = S(0.0);  // previous tip acceleration, previous link frame
    for (int i = 0; i < nl; ++i) {
      const LinkData& l = links_[static_cast<std::size_t>(i)];
      ad += qd(i);
      add += qdd(i);
      Frame& F = fr[static_cast<std::size_t>(i)];
      const S beta = st_prev + q(i);
      F.cb = cos(beta);
      F.sb = sin(beta);
      const S ax = F.cb * px + F.sb * py, ay = F.cb * py - F.sb * px;  // ö_i in frame i
      S w0 = S(0.0), v1 = S(0.0), v2 = S(0.0), xv2 = S(0.0), dmd = S(0.0), dmdd = S(0.0);
      S wt = S(0.0), wtd = S(0.0), wtdd = S(0.0), st = S(0.0), std_ = S(0.0), stdd = S(0.0);
      for (int j = 0; j < l.modes; ++j) {
        const int a = l.offset + j;
        w0 += l.v(j) * q(a);
        v1 += l.v(j) * qd(a);
        v2 += l.v(j) * qdd(a);
        xv2 += l.xv(j) * qdd(a);
        wt += l.tip(j) * q(a);
        wtd += l.tip(j) * qd(a);
        wtdd += l.tip(j) * qdd(a);
        st += l.tip_slope(j) * q(a);
        std_ += l.tip_slope(j) * qd(a);
        stdd += l.tip_slope(j) * qdd(a);
        S mq = S(0.0), mqd = S(0.0), mqdd = S(0.0);
        for (int k = 0; k < l.modes; ++k) {
          const int b = l.offset + k;
          mq += l.mphi(j, k) * q(b);
          mqd += l.mphi(j, k) * qd(b);
          mqdd += l.mphi(j, k) * qdd(b);
        }
        dmd += q(a) * mqd;   // δᵀ M δ̇
        dmdd += q(a) * mq;   // δᵀ M δ
        // own modal force ∫γ (0, φ_j) · (ö_i + a_loc); the tail's part is added later
        f(a) = ay * l.v(j) + add * l.xv(j) - ad * ad * mq + mqdd;
      }
      // ∫γ a_loc = α̈ (−W0, s1) − α̇² (s1, W0) + 2 α̇ (−V1, 0) + (0, V2)
      const S lx = -(add * w0) - ad * ad * l.s1 - 2.0 * ad * v1;
      const S ly = add * l.s1 - ad * ad * w0 + v2;
      const S mtot = S(l.mass + l.hub_mass);
      F.fx = mtot * ax + lx;
      F.fy = mtot * ay + ly;
      // m_i = (s1, W0) × ö_i + α̈ (s2 + δᵀMδ) + 2 α̇ δᵀMδ̇ + xv·δ̈, plus the hub rotor
      F.m = l.s1 * ay - w0 * ax + add * (l.s2 + dmdd) + 2.0 * ad * dmd + xv2 + l.hub_inertia * add;
      F.wt = wt;
      // tip acceleration in frame i: ö_i + α̈ (−wt, ℓ) − α̇² (ℓ, wt) + 2 α̇ (−ẇt, 0) + (0, ẅt)
      px = ax - add * wt - ad * ad * l.length - 2.0 * ad * wtd;
      py = ay + add * l.length - ad * ad * wt + wtdd;
      st_prev = st;
      ad += std_;
      add += stdd;
    }
    // payload at the tip (force in the last link's frame), turning with the tip tangent
    S Fx = S(p_.payload_mass) * px, Fy = S(p_.payload_mass) * py;
    S M = S(p_.payload_inertia) * add;
    for (int j = nl - 1; j >= 0; --j) {
      const LinkData& l = links_[static_cast<std::size_t>(j)];
      const Frame& F = fr[static_cast<std::size_t>(j)];
      // the tail (beyond link j, about o_{j+1}, in frame j) acts on link j's modes
      for (int k = 0; k < l.modes; ++k) f(l.offset + k) += l.tip(k) * Fy + l.tip_slope(k) * M;
      // shift the tail to o_j (tip vector (ℓ, wt) in frame j) and add link j with its hub
      M += l.length * Fy - F.wt * Fx + F.m;
      Fx += F.fx;
      Fy += F.fy;
      f(j) = M;
      // to the previous link's frame: rotate by β_j
      const S gx = F.cb * Fx - F.sb * Fy, gy = F.sb * Fx + F.cb * Fy;
      Fx = gx;
      Fy = gy;
    }
  }
  /// Whether recursive_forces_t applies (InertiaForm::full).
  bool recursive_forces_apply() const { return p_.inertia_form == InertiaForm::full; }

  MatrixXd stiffness() const override {
    MatrixXd k = MatrixXd::Zero(dofs_, dofs_);
    for (const LinkData& l : links_)
      if (l.modes > 0) k.block(l.offset, l.offset, l.modes, l.modes) = l.k;
    return k;
  }
  MatrixXd damping() const override {
    MatrixXd d = MatrixXd::Zero(dofs_, dofs_);
    for (const LinkData& l : links_)
      if (l.modes > 0) d.diagonal().segment(l.offset, l.modes) = l.d;
    return d;
  }
  /// G = [I; 0]: torques on the joint rows only (eq. (2)).
  MatrixXd input_map() const override {
    MatrixXd g = MatrixXd::Zero(dofs_, joints());
    g.topRows(joints()).setIdentity();
    return g;
  }
  /// Φ = [I, Φ_e], Φ_e = blockdiag φ_ij(ℓ_i)/ℓ_i (eqs. (3)–(4)).
  MatrixXd output_map() const override {
    MatrixXd phi = MatrixXd::Zero(joints(), dofs_);
    phi.leftCols(joints()).setIdentity();
    for (int i = 0; i < joints(); ++i) {
      const LinkData& l = links_[static_cast<std::size_t>(i)];
      if (l.modes > 0) phi.row(i).segment(l.offset, l.modes) = l.tip.transpose() / l.length;
    }
    return phi;
  }

  /// Planar position of the point x ∈ [0, ℓ_i] of link i (0-based) at q (m).
  Eigen::Vector2d point(int i, double x, const VectorXd& q) const {
    check_q("q", q);
    flexinv::detail::require(i >= 0 && i < joints(), "Manipulator::point: link index must be in [0, ",
                             joints(), ") (got ", i, ")");
    Eigen::Vector2d o = Eigen::Vector2d::Zero();
    double alpha = 0;
    for (int k = 0;; ++k) {
      const LinkData& l = links_[static_cast<std::size_t>(k)];
      alpha += q(k);
      const double xx = (k == i) ? x : l.length;
      double w = 0;
      for (int j = 0; j < l.modes; ++j)
        w += q(l.offset + j) * (k == i ? modes_[static_cast<std::size_t>(k)]->phi(j, xx) : l.tip(j));
      const Eigen::Vector2d local(xx, w);
      const Eigen::Vector2d p = o + Eigen::Rotation2Dd(alpha) * local;
      if (k == i) return p;
      o = p;
      for (int j = 0; j < l.modes; ++j) alpha += q(l.offset + j) * l.tip_slope(j);
    }
  }
  /// Planar position of the arm tip (end of the last link) at q (m).
  Eigen::Vector2d tip_position(const VectorXd& q) const {
    return point(joints() - 1, links_.back().length, q);
  }

 private:
  void fill_modes(int i, LinkData& d) {
    const LinkParameters& l = p_.links[static_cast<std::size_t>(i)];
    const bool last = i + 1 == static_cast<int>(p_.links.size());
    BeamParameters bp{l.length, l.mass / l.length, l.flexural_rigidity, 0.0, 0.0};
    if (p_.mode_shapes == ModeShapes::tip_mass) {
      const LinkParameters* next = last ? nullptr : &p_.links[static_cast<std::size_t>(i) + 1];
      bp.tip_mass = last ? p_.payload_mass : next->hub_mass;
      bp.tip_inertia = last ? p_.payload_inertia : next->hub_inertia;
    }
    const BeamModes beam(bp, l.modes);
    const int m = l.modes;
    const double gamma = bp.linear_density, ei = bp.flexural_rigidity, h = l.length;
    d.v = VectorXd::Zero(m);
    d.xv = VectorXd::Zero(m);
    d.mphi = MatrixXd::Zero(m, m);
    d.k = MatrixXd::Zero(m, m);
    d.tip = beam.tip_values();
    d.tip_slope = beam.tip_slopes();
    d.omega = beam.frequencies();
    d.d = VectorXd::Zero(m);
    for (int j = 0; j < m; ++j)
      if (l.damping_ratio.size() == m) d.d(j) = 2.0 * l.damping_ratio(j) * d.omega(j) * gamma;
    // Composite Gauss–Legendre quadrature, exact to rounding for these smooth shapes.
    VectorXd gx, gw;
    detail::gauss_legendre01(16, gx, gw);
    const int panels = 4 + 2 * m;
    VectorXd f(m), f2(m);
    for (int pnl = 0; pnl < panels; ++pnl) {
      for (int g = 0; g < gx.size(); ++g) {
        const double x = h * (pnl + gx(g)) / panels;
        const double wq = h * gw(g) / panels;
        for (int j = 0; j < m; ++j) {
          f(j) = beam.phi(j, x);
          f2(j) = beam.ddphi(j, x);
        }
        d.v += wq * gamma * f;
        d.xv += wq * gamma * x * f;
        d.mphi += wq * gamma * f * f.transpose();
        d.k += wq * ei * f2 * f2.transpose();
      }
    }
    modes_.resize(p_.links.size());
    modes_[static_cast<std::size_t>(i)] = beam;
  }

  ManipulatorParameters p_;
  std::vector<LinkData> links_;
  std::vector<std::optional<BeamModes>> modes_;  // mode shapes per link (empty: rigid)
  int dofs_ = 0;
};

// Compiled once in src/model/lagrangian.cpp (compile time, docs/build.md).
extern template class detail::LagrangianModel<Manipulator>;

}  // namespace flexinv::model
