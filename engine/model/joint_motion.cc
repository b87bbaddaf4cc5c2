#include "engine/model/joint_motion.h"

#include <cmath>
#include <numbers>
#include <utility>

namespace dlcc::engine {

JointMotion JointMotion::Constant(double q_rad) {
  JointMotion m;
  m.kind_ = Kind::kConstant;
  m.mean_ = q_rad;
  return m;
}

JointMotion JointMotion::Fourier(double period_s, double mean_rad, std::vector<double> cos_rad,
                                 std::vector<double> sin_rad) {
  JointMotion m;
  m.kind_ = Kind::kFourier;
  m.period_ = period_s;
  m.mean_ = mean_rad;
  m.cos_ = std::move(cos_rad);
  m.sin_ = std::move(sin_rad);
  return m;
}

JointMotion JointMotion::Samples(std::vector<double> t_s, std::vector<double> q_rad) {
  JointMotion m;
  m.kind_ = Kind::kSamples;
  m.t_ = std::move(t_s);
  m.q_ = std::move(q_rad);
  if (!m.IsValid(nullptr)) return m;
  // Natural cubic spline: second derivatives s with s_0 = s_{n-1} = 0 and C2 continuity at the
  // inner samples (a tridiagonal system, solved by the Thomas algorithm).
  const size_t n = m.t_.size();
  m.second_.assign(n, 0.0);
  if (n < 3) return m;
  std::vector<double> diagonal(n, 0.0), rhs(n, 0.0), upper(n, 0.0);
  for (size_t i = 1; i + 1 < n; ++i) {
    const double h0 = m.t_[i] - m.t_[i - 1], h1 = m.t_[i + 1] - m.t_[i];
    const double lower = h0 / 6.0;
    diagonal[i] = (h0 + h1) / 3.0;
    upper[i] = h1 / 6.0;
    rhs[i] = (m.q_[i + 1] - m.q_[i]) / h1 - (m.q_[i] - m.q_[i - 1]) / h0;
    if (i > 1) {
      const double factor = lower / diagonal[i - 1];
      diagonal[i] -= factor * upper[i - 1];
      rhs[i] -= factor * rhs[i - 1];
    }
  }
  for (size_t i = n - 2; i >= 1; --i) {
    m.second_[i] = (rhs[i] - upper[i] * m.second_[i + 1]) / diagonal[i];
  }
  return m;
}

DrivenState JointMotion::At(double t) const {
  DrivenState s;
  switch (kind_) {
    case Kind::kConstant:
      s.q = mean_;
      break;
    case Kind::kFourier: {
      const double w = 2.0 * std::numbers::pi / period_;
      s.q = mean_;
      for (size_t k = 1; k <= cos_.size() || k <= sin_.size(); ++k) {
        const double a = k <= cos_.size() ? cos_[k - 1] : 0.0;
        const double b = k <= sin_.size() ? sin_[k - 1] : 0.0;
        const double kw = static_cast<double>(k) * w;
        const double c = std::cos(kw * t), sn = std::sin(kw * t);
        s.q += a * c + b * sn;
        s.qd += kw * (b * c - a * sn);
        s.qdd -= kw * kw * (a * c + b * sn);
      }
      break;
    }
    case Kind::kSamples: {
      if (t <= t_.front()) return {q_.front(), 0.0, 0.0};
      if (t >= t_.back()) return {q_.back(), 0.0, 0.0};
      size_t i = 0;
      while (t > t_[i + 1]) ++i;
      const double h = t_[i + 1] - t_[i];
      const double a = (t_[i + 1] - t) / h, b = (t - t_[i]) / h;
      const double s0 = second_[i], s1 = second_[i + 1];
      s.q = a * q_[i] + b * q_[i + 1] + ((a * a * a - a) * s0 + (b * b * b - b) * s1) * h * h / 6.0;
      s.qd = (q_[i + 1] - q_[i]) / h - (3.0 * a * a - 1.0) * h / 6.0 * s0 + (3.0 * b * b - 1.0) * h / 6.0 * s1;
      s.qdd = a * s0 + b * s1;
      break;
    }
  }
  return s;
}

bool JointMotion::IsConstant() const {
  if (kind_ == Kind::kConstant) return true;
  if (kind_ == Kind::kFourier) {
    for (double c : cos_) if (c != 0.0) return false;
    for (double c : sin_) if (c != 0.0) return false;
    return true;
  }
  for (double q : q_) if (q != q_.front()) return false;
  return true;
}

bool JointMotion::IsValid(std::string* why) const {
  auto fail = [why](const char* message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (!std::isfinite(mean_)) return fail("the mean angle is not finite");
  if (kind_ == Kind::kFourier) {
    if (!(period_ > 0.0) || !std::isfinite(period_)) return fail("the period must be positive");
    for (const std::vector<double>* v : {&cos_, &sin_}) {
      for (double c : *v) if (!std::isfinite(c)) return fail("a Fourier coefficient is not finite");
    }
  }
  if (kind_ == Kind::kSamples) {
    if (t_.size() < 2) return fail("at least two samples are needed");
    if (q_.size() != t_.size()) return fail("the angles and the times differ in number");
    for (size_t i = 0; i < t_.size(); ++i) {
      if (!std::isfinite(t_[i]) || !std::isfinite(q_[i])) return fail("a sample is not finite");
      if (i > 0 && !(t_[i] > t_[i - 1])) return fail("the sample times must increase");
    }
  }
  return true;
}

}  // namespace dlcc::engine
