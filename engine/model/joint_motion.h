// The prescribed motion of a joint the task does not move: a walking biped's legs follow a gait
// while its arm carries the payload. A JointMotion gives the joint's angle, rate and acceleration
// at any time, from one of three descriptions:
//   * Constant: the held posture (a model freezes such a joint, so it is exactly a standing one);
//   * Fourier: a periodic gait q(t) = mean + sum_k a_k cos(k w t) + b_k sin(k w t), w = 2 pi / period;
//   * Samples: q at increasing times through a natural cubic spline (C2, so q'' is continuous),
//     held at its end values (zero rate and acceleration) outside the sampled span.
// Immutable once made; safe to share between threads.
#pragma once

#include <string>
#include <vector>

namespace dlcc::engine {

struct DrivenState {
  double q = 0.0;    // rad
  double qd = 0.0;   // rad/s
  double qdd = 0.0;  // rad/s^2
};

class JointMotion {
 public:
  static JointMotion Constant(double q_rad);
  // cos_rad[k - 1] and sin_rad[k - 1] multiply cos(k w t) and sin(k w t); period_s > 0.
  static JointMotion Fourier(double period_s, double mean_rad, std::vector<double> cos_rad, std::vector<double> sin_rad);
  // At least two samples, times strictly increasing; checked by IsValid.
  static JointMotion Samples(std::vector<double> t_s, std::vector<double> q_rad);

  DrivenState At(double t_s) const;
  // True when the angle never changes (Constant, or a Fourier series without terms): the joint
  // can be frozen at At(0).q.
  bool IsConstant() const;
  // The description is usable (finite numbers, a positive period, increasing sample times, as many
  // angles as times); otherwise says why.
  bool IsValid(std::string* why) const;

 private:
  enum class Kind { kConstant, kFourier, kSamples };
  Kind kind_ = Kind::kConstant;
  double mean_ = 0.0, period_ = 1.0;
  std::vector<double> cos_, sin_;
  std::vector<double> t_, q_, second_;  // samples and the spline's second derivatives there
};

}  // namespace dlcc::engine
