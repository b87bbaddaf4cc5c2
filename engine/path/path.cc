#include "engine/path/path.h"

#include <cmath>

#include "engine/util/demand.h"

namespace dlcc::engine {

TimeLawValue EvaluateTimeLaw(TimeLaw law, double t_s, double duration_s) {
  const double T = duration_s;
  const double u = t_s / T;
  TimeLawValue v;
  switch (law) {
    case TimeLaw::kCubic:
      v.s = u * u * (3.0 - 2.0 * u);
      v.s_t = 6.0 * u * (1.0 - u) / T;
      v.s_tt = (6.0 - 12.0 * u) / (T * T);
      v.s_ttt = -12.0 / (T * T * T);
      break;
    case TimeLaw::kQuintic:
      v.s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
      v.s_t = 30.0 * u * u * (1.0 - u) * (1.0 - u) / T;
      v.s_tt = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (T * T);
      v.s_ttt = 60.0 * (1.0 - 6.0 * u + 6.0 * u * u) / (T * T * T);
      break;
  }
  return v;
}

Curve Curve::Linear(const Eigen::Vector3d& start, const Eigen::Vector3d& end) {
  Curve c;
  c.kind_ = Kind::kLinear;
  c.dimension_ = 3;
  c.a_ = start;
  c.b_ = end;
  return c;
}

Curve Curve::Circular(const Eigen::Vector3d& center, double radius, double start_angle_rad,
                      double end_angle_rad) {
  Curve c;
  c.kind_ = Kind::kCircular;
  c.dimension_ = 3;
  c.a_ = center;
  c.radius_ = radius;
  c.angle0_ = start_angle_rad;
  c.angle1_ = end_angle_rad;
  return c;
}

Curve Curve::Spline(const std::vector<Eigen::VectorXd>& points) {
  DLCC_DEMAND(points.size() >= 2);
  Curve c;
  c.kind_ = Kind::kSpline;
  c.dimension_ = static_cast<int>(points[0].size());
  c.points_ = points;
  const size_t count = points.size();
  c.knots_.assign(count, 0.0);
  for (size_t i = 1; i < count; ++i) {
    const double chord = (points[i] - points[i - 1]).norm();
    DLCC_DEMAND(chord > 0.0);
    c.knots_[i] = c.knots_[i - 1] + chord;
  }
  for (double& k : c.knots_) k /= c.knots_.back();
  // Natural spline: second derivatives zero at both ends; tridiagonal solve (Thomas).
  c.second_.assign(count, Eigen::VectorXd::Zero(c.dimension_));
  if (count > 2) {
    const size_t inner = count - 2;
    std::vector<double> diag(inner), upper(inner);
    std::vector<Eigen::VectorXd> rhs(inner);
    for (size_t j = 0; j < inner; ++j) {
      const size_t i = j + 1;
      const double h0 = c.knots_[i] - c.knots_[i - 1];
      const double h1 = c.knots_[i + 1] - c.knots_[i];
      diag[j] = 2.0 * (h0 + h1);
      upper[j] = h1;
      rhs[j] = 6.0 * ((points[i + 1] - points[i]) / h1 - (points[i] - points[i - 1]) / h0);
    }
    for (size_t j = 1; j < inner; ++j) {
      const double lower = c.knots_[j + 1] - c.knots_[j];  // h0 of row j
      const double factor = lower / diag[j - 1];
      diag[j] -= factor * upper[j - 1];
      rhs[j] -= factor * rhs[j - 1];
    }
    for (size_t j = inner; j-- > 0;) {
      Eigen::VectorXd value = rhs[j];
      if (j + 1 < inner) value -= upper[j] * c.second_[j + 2];
      c.second_[j + 1] = value / diag[j];
    }
  }
  return c;
}

void Curve::Evaluate(double s, CurveSample* out) const {
  switch (kind_) {
    case Kind::kLinear:
      out->value = a_ + s * (b_ - a_);
      out->d1 = b_ - a_;
      out->d2 = Eigen::VectorXd::Zero(3);
      out->d3 = Eigen::VectorXd::Zero(3);
      return;
    case Kind::kCircular: {
      const double span = angle1_ - angle0_;
      const double angle = angle0_ + s * span;
      const double c = std::cos(angle), sn = std::sin(angle);
      const double r = radius_;
      out->value = a_ + Eigen::Vector3d(r * c, 0.0, r * sn);
      out->d1 = Eigen::Vector3d(-r * sn, 0.0, r * c) * span;
      out->d2 = Eigen::Vector3d(-r * c, 0.0, -r * sn) * (span * span);
      out->d3 = Eigen::Vector3d(r * sn, 0.0, -r * c) * (span * span * span);
      return;
    }
    case Kind::kSpline: {
      size_t i = 1;
      while (i + 1 < knots_.size() && s > knots_[i]) ++i;
      const double x0 = knots_[i - 1], x1 = knots_[i], h = x1 - x0;
      const Eigen::VectorXd& y0 = points_[i - 1];
      const Eigen::VectorXd& y1 = points_[i];
      const Eigen::VectorXd& m0 = second_[i - 1];
      const Eigen::VectorXd& m1 = second_[i];
      const double A = (x1 - s) / h, B = (s - x0) / h;
      out->value = A * y0 + B * y1 + ((A * A * A - A) * m0 + (B * B * B - B) * m1) * (h * h / 6.0);
      out->d1 = (y1 - y0) / h + ((1.0 - 3.0 * A * A) * m0 + (3.0 * B * B - 1.0) * m1) * (h / 6.0);
      out->d2 = A * m0 + B * m1;
      out->d3 = (m1 - m0) / h;
      return;
    }
  }
}

int Task::TaskDimension() const {
  if (space == Space::kJoint) return path.dimension();
  return coordinates.Count();
}

namespace {

// The rotation from start to end as an angle in [0, pi] about a unit axis of the start's frame.
Eigen::AngleAxisd Turn(const Eigen::Quaterniond& start, const Eigen::Quaterniond& end) {
  return Eigen::AngleAxisd(start.conjugate() * end);
}

}  // namespace

ToolTarget Task::TargetAt(double s, const Eigen::Vector3d& point_m) const {
  ToolTarget target;
  target.position_m = point_m;
  target.direction = axis_direction;
  if (coordinates.orientation == OrientationMode::kFull) {
    const Eigen::AngleAxisd turn = Turn(orientation_start, orientation_end);
    target.rotation = orientation_start.toRotationMatrix() *
                      Eigen::AngleAxisd(s * turn.angle(), turn.axis()).toRotationMatrix();
  }
  return target;
}

Eigen::Vector3d Task::OrientationRatePerS() const {
  if (coordinates.orientation != OrientationMode::kFull) return Eigen::Vector3d::Zero();
  const Eigen::AngleAxisd turn = Turn(orientation_start, orientation_end);
  // R(s) = R0 exp(s theta [k]): body rate theta k, which R(s) maps to R0 theta k in the world.
  return orientation_start.toRotationMatrix() * (turn.angle() * turn.axis());
}

}  // namespace dlcc::engine
