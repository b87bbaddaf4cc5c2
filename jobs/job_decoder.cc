// Job description -> Job. Follows docs/JOB_FORMAT.md key by key; what JSON Schema cannot say
// (sizes that must agree, ordered limits, reachable endpoints) is checked here too.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "engine/dynamics/dynamics.h"
#include "engine/dynamics/support_schedule.h"
#include "engine/ik/inverse_kinematics.h"
#include "engine/model/builders.h"
#include "jobs/job.h"
#include "jobs/json_reader.h"
#include "jobs/tool_decoder.h"
#include "jobs/solver_decoder.h"

namespace dlcc::jobs {
namespace {

using internal::Bound;
using internal::Json;
using internal::ObjectReader;

constexpr size_t kMaxLinks = 12;
constexpr size_t kMaxPoints = 100;
constexpr size_t kMaxNameLength = 200;
constexpr size_t kMaxUrdfBytes = 1 << 20;
constexpr double kMaxDuration_s = 3600.0;
const Bound kPositive{0.0, true};
const Bound kNonNegative{0.0, false};

// A point [x, z] (planar) or [x, y, z].
struct Point {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  int dimension = 0;
};

std::optional<Point> ReadPoint(const Json& value, const std::string& pointer, Problems* problems) {
  auto numbers = internal::AsNumbers(value, pointer, 2, 3, std::nullopt, std::nullopt, problems);
  if (!numbers) return std::nullopt;
  Point p;
  p.dimension = static_cast<int>(numbers->size());
  p.xyz = p.dimension == 2 ? Eigen::Vector3d((*numbers)[0], 0.0, (*numbers)[1])
                           : Eigen::Vector3d((*numbers)[0], (*numbers)[1], (*numbers)[2]);
  return p;
}

std::optional<Eigen::Vector2d> ReadXZ(ObjectReader& reader, std::string_view key, bool required,
                                      Problems* problems) {
  const Json* value = reader.Get(key, required);
  if (value == nullptr) return std::nullopt;
  auto numbers = internal::AsNumbers(*value, reader.PointerTo(key), 2, 2, std::nullopt,
                                     std::nullopt, problems);
  if (!numbers) return std::nullopt;
  return Eigen::Vector2d((*numbers)[0], (*numbers)[1]);
}

// A joint's drive as the joint sees it.
struct Drive {
  engine::Motor motor;
  double armature_kgm2 = 0.0;
};

// {stall_torque_Nm, no_load_speed_rad_s, gear_ratio, rotor_inertia_kgm2}: the motor's own values
// and its gear; the joint sees G k1, w0 / G and the reflected rotor inertia G^2 J_rotor.
std::optional<Drive> ReadMotor(const Json& value, const std::string& pointer, Problems* problems) {
  ObjectReader r(value, pointer, problems);
  auto stall = r.Number("stall_torque_Nm", true, kPositive);
  auto speed = r.Number("no_load_speed_rad_s", true, kPositive);
  auto gear = r.Number("gear_ratio", false, kPositive, Bound{1e4});
  auto rotor = r.Number("rotor_inertia_kgm2", false, kNonNegative, Bound{1e3});
  r.Finish();
  if (!stall || !speed) return std::nullopt;
  const double G = gear.value_or(1.0);
  return Drive{engine::Motor{G * *stall, *speed / G}, G * G * rotor.value_or(0.0)};
}

// `urdf`: a URDF robot's support, which may name its other foot's link (other_foot_link).
std::optional<engine::SupportSpec> ReadSupport(const Json& value, const std::string& pointer,
                                               Problems* problems, bool urdf = false) {
  ObjectReader r(value, pointer, problems);
  engine::SupportSpec support;
  const size_t before = problems->size();
  if (urdf) {
    if (auto link = r.String("other_foot_link", false, 256)) support.other_foot_link = *link;
  }
  if (auto ankle = ReadXZ(r, "ankle_m", true, problems)) support.ankle_m = *ankle;
  if (auto heel = r.Number("heel_m", true, kPositive)) support.heel_m = *heel;
  if (auto toe = r.Number("toe_m", true, kPositive)) support.toe_m = *toe;
  if (const Json* masses = r.Get("static_masses", false)) {
    const std::string list_pointer = r.PointerTo("static_masses");
    if (!masses->is_array()) {
      problems->Add(list_pointer, "type", "must be an array, got " + internal::TypeName(*masses));
    } else if (masses->size() > 100) {
      problems->Add(list_pointer, "size", "must have at most 100 entries");
    } else {
      for (size_t i = 0; i < masses->size(); ++i) {
        ObjectReader m((*masses)[i], JoinPointer(list_pointer, i), problems);
        engine::StaticMassSpec spec;
        if (auto mass = m.Number("mass_kg", true, kPositive)) spec.mass_kg = *mass;
        if (auto com = ReadXZ(m, "com_m", true, problems)) spec.com_m = *com;
        m.Finish();
        support.static_masses.push_back(spec);
      }
    }
  }
  r.Finish();
  if (problems->size() != before) return std::nullopt;
  return support;
}

std::optional<engine::Model> ReadPlanarChain(const Json& value, const std::string& pointer,
                                             Problems* problems) {
  ObjectReader r(value, pointer, problems);
  if (!r.ok()) return std::nullopt;
  const size_t before = problems->size();
  engine::PlanarChainSpec spec;
  if (auto base = ReadXZ(r, "base_m", true, problems)) spec.base_m = *base;
  if (auto tip = r.Number("tip_mass_kg", true, kNonNegative)) spec.tip_mass_kg = *tip;
  if (const Json* support = r.Get("support", false)) {
    spec.support = ReadSupport(*support, r.PointerTo("support"), problems);
  }
  if (const Json* links = r.Get("links", true)) {
    const std::string links_pointer = r.PointerTo("links");
    if (!links->is_array()) {
      problems->Add(links_pointer, "type", "must be an array of links, got " +
                                               internal::TypeName(*links));
    } else if (links->empty() || links->size() > kMaxLinks) {
      problems->Add(links_pointer, "size", "must have 1 to " + std::to_string(kMaxLinks) +
                                               " links, got " + std::to_string(links->size()));
    } else {
      for (size_t i = 0; i < links->size(); ++i) {
        ObjectReader l((*links)[i], JoinPointer(links_pointer, i), problems);
        engine::PlanarLinkSpec link;
        auto length = l.Number("length_m", true, kPositive);
        if (length) link.length_m = *length;
        if (auto mass = l.Number("mass_kg", true, kNonNegative)) link.mass_kg = *mass;
        if (auto com = l.Number("com_m", true, kNonNegative)) {
          link.com_m = *com;
          if (length && *com > *length) {
            problems->Add(l.PointerTo("com_m"), "out_of_range",
                          "must be <= length_m (" + std::to_string(*length) + "), got " +
                              std::to_string(*com));
          }
        }
        if (auto inertia = l.Number("inertia_kgm2", true, kNonNegative)) link.inertia_kgm2 = *inertia;
        if (const Json* joint = l.Get("joint", false)) {
          ObjectReader j(*joint, l.PointerTo("joint"), problems);
          auto lower = j.Number("lower_rad", true);
          auto upper = j.Number("upper_rad", true);
          j.Finish();
          if (lower && upper) {
            if (!(*lower < *upper)) {
              problems->Add(j.PointerTo("upper_rad"), "order",
                            "must be > lower_rad (" + std::to_string(*lower) + "), got " +
                                std::to_string(*upper));
            }
            link.lower_rad = *lower;
            link.upper_rad = *upper;
          }
        }
        if (const Json* motor = l.Get("motor", true)) {
          if (auto drive = ReadMotor(*motor, l.PointerTo("motor"), problems)) {
            link.motor = drive->motor;
            link.armature_kgm2 = drive->armature_kgm2;
          }
        }
        l.Finish();
        spec.links.push_back(link);
      }
    }
  }
  r.Finish();
  if (problems->size() != before) return std::nullopt;
  return engine::BuildPlanarChain(spec);
}

std::string ModelErrorCode(engine::ModelErrorKind kind) {
  switch (kind) {
    case engine::ModelErrorKind::kInvalidUrdf:
      return "invalid_urdf";
    case engine::ModelErrorKind::kUnknownJoint:
    case engine::ModelErrorKind::kNotRevolute:
    case engine::ModelErrorKind::kUnknownLink:
      return "unknown_joint";
    case engine::ModelErrorKind::kMissingMotor:
      return "required";
  }
  return "invalid_urdf";
}

// robot.motions: {joint name: motion}, each motion exactly one of
//   {"constant_rad": q}, {"fourier": {"period_s", "mean_rad", "cos_rad": [...], "sin_rad": [...]}},
//   {"samples": {"t_s": [...], "q_rad": [...]}} (natural cubic spline; times increasing).
std::map<std::string, engine::JointMotion> ReadMotions(const Json& value, const std::string& pointer,
                                                       Problems* problems) {
  std::map<std::string, engine::JointMotion> motions;
  if (!value.is_object()) {
    problems->Add(pointer, "type", "must be an object {joint name: motion}, got " + internal::TypeName(value));
    return motions;
  }
  if (value.size() > kMaxLinks) {
    problems->Add(pointer, "size", "may prescribe at most " + std::to_string(kMaxLinks) + " joints, got " +
                                       std::to_string(value.size()));
    return motions;
  }
  for (auto it = value.begin(); it != value.end(); ++it) {
    const std::string at = JoinPointer(pointer, it.key());
    ObjectReader m(it.value(), at, problems);
    if (!m.ok()) continue;
    const int kinds = static_cast<int>(m.Has("constant_rad")) + static_cast<int>(m.Has("fourier")) +
                      static_cast<int>(m.Has("samples"));
    if (kinds != 1) {
      problems->Add(at, "exclusive", "must give exactly one of constant_rad, fourier, samples; got " +
                                         std::to_string(kinds));
      continue;
    }
    const size_t before = problems->size();
    if (auto angle = m.Number("constant_rad", false, Bound{-100.0}, Bound{100.0})) {
      motions.emplace(it.key(), engine::JointMotion::Constant(*angle));
    } else if (const Json* fourier = m.Get("fourier", false)) {
      ObjectReader f(*fourier, m.PointerTo("fourier"), problems);
      const auto period = f.Number("period_s", true, Bound{0.0, true}, Bound{1e4});
      const auto mean = f.Number("mean_rad", true, Bound{-100.0}, Bound{100.0});
      const auto cos = f.Numbers("cos_rad", false, 0, 64, Bound{-100.0}, Bound{100.0});
      const auto sin = f.Numbers("sin_rad", false, 0, 64, Bound{-100.0}, Bound{100.0});
      f.Finish();
      if (period && mean && problems->size() == before) {
        motions.emplace(it.key(), engine::JointMotion::Fourier(*period, *mean, cos.value_or(std::vector<double>{}),
                                                               sin.value_or(std::vector<double>{})));
      }
    } else if (const Json* samples = m.Get("samples", false)) {
      ObjectReader g(*samples, m.PointerTo("samples"), problems);
      const auto t = g.Numbers("t_s", true, 2, 10000, Bound{0.0}, Bound{1e4});
      const auto q = g.Numbers("q_rad", true, 2, 10000, Bound{-100.0}, Bound{100.0});
      g.Finish();
      if (t) {
        for (size_t k = 1; k < t->size(); ++k) {
          if (!((*t)[k] > (*t)[k - 1])) {
            problems->Add(JoinPointer(g.PointerTo("t_s"), k), "order",
                          "the sample times must increase, got " + std::to_string((*t)[k]) + " after " +
                              std::to_string((*t)[k - 1]));
            break;
          }
        }
      }
      if (t && q && t->size() != q->size()) {
        problems->Add(g.PointerTo("q_rad"), "size_mismatch",
                      "must have one angle per sample time (" + std::to_string(t->size()) + "), got " +
                          std::to_string(q->size()));
      }
      if (t && q && problems->size() == before) motions.emplace(it.key(), engine::JointMotion::Samples(*t, *q));
    }
    m.Finish();
  }
  return motions;
}

// The model's errors (ModelError::where, "motions/knee") as problems under `pointer`; errors about
// the motions go under `motions_pointer` (robot.motions sits beside the model's source).
void AddModelErrors(const std::vector<engine::ModelError>& errors, const std::string& pointer,
                    const std::string& motions_pointer, Problems* problems) {
  for (const engine::ModelError& e : errors) {
    const bool motion = e.where.rfind("motions/", 0) == 0;
    std::string where = motion ? motions_pointer : pointer;
    const std::string rest = motion ? e.where.substr(std::string("motions/").size()) : e.where;
    size_t start = 0;
    while (start <= rest.size()) {
      const size_t slash = rest.find('/', start);
      const size_t end = slash == std::string::npos ? rest.size() : slash;
      where = JoinPointer(where, rest.substr(start, end - start));
      start = end + 1;
    }
    problems->Add(where, ModelErrorCode(e.kind), e.message);
  }
}

std::optional<engine::Model> ReadUrdf(const Json& value, const std::string& pointer,
                                      const std::map<std::string, engine::JointMotion>& motions,
                                      Problems* problems, std::vector<std::string>* motor_sources) {
  ObjectReader r(value, pointer, problems);
  if (!r.ok()) return std::nullopt;
  const size_t before = problems->size();
  engine::UrdfSpec spec;
  if (auto xml = r.String("xml", true, kMaxUrdfBytes)) spec.xml = *xml;
  if (const Json* active = r.Get("active_joints", true)) {
    const std::string p = r.PointerTo("active_joints");
    if (!active->is_array()) {
      problems->Add(p, "type", "must be an array of joint names, got " + internal::TypeName(*active));
    } else if (active->empty() || active->size() > kMaxLinks) {
      problems->Add(p, "size", "must name 1 to " + std::to_string(kMaxLinks) + " joints, got " +
                                   std::to_string(active->size()));
    } else {
      std::set<std::string> seen;
      for (size_t i = 0; i < active->size(); ++i) {
        const Json& name = (*active)[i];
        if (!name.is_string() || name.get<std::string>().empty()) {
          problems->Add(JoinPointer(p, i), "type", "must be a joint name");
          continue;
        }
        if (!seen.insert(name.get<std::string>()).second) {
          problems->Add(JoinPointer(p, i), "order", "repeats joint '" + name.get<std::string>() + "'");
        }
        spec.active_joints.push_back(name.get<std::string>());
      }
    }
  }
  if (const Json* posture = r.Get("posture_rad", false)) {
    const std::string p = r.PointerTo("posture_rad");
    if (!posture->is_object()) {
      problems->Add(p, "type", "must be an object {joint name: angle}");
    } else {
      for (auto it = posture->begin(); it != posture->end(); ++it) {
        if (auto angle = internal::AsNumber(it.value(), JoinPointer(p, it.key()), problems)) {
          spec.posture_rad[it.key()] = *angle;
        }
      }
    }
  }
  if (const Json* tool = r.Get("tool", true)) {
    ObjectReader t(*tool, r.PointerTo("tool"), problems);
    if (auto link = t.String("link", true, 200)) spec.tool_link = *link;
    if (auto offset = t.Numbers("offset_m", true, 3, 3)) {
      spec.tool_offset_m = Eigen::Vector3d((*offset)[0], (*offset)[1], (*offset)[2]);
    }
    t.Finish();
  }
  if (auto tip = r.Number("tip_mass_kg", true, kNonNegative)) spec.tip_mass_kg = *tip;
  if (const Json* motors = r.Get("motors", false)) {
    const std::string p = r.PointerTo("motors");
    if (!motors->is_object()) {
      problems->Add(p, "type", "must be an object {joint name: motor}");
    } else {
      for (auto it = motors->begin(); it != motors->end(); ++it) {
        if (auto drive = ReadMotor(it.value(), JoinPointer(p, it.key()), problems)) {
          spec.motors[it.key()] = drive->motor;
          if (drive->armature_kgm2 > 0.0) spec.armature_kgm2[it.key()] = drive->armature_kgm2;
        }
      }
    }
  }
  if (auto limits = r.Bool("use_urdf_limits", false)) spec.use_urdf_limits = *limits;
  if (const Json* support = r.Get("support", false)) {
    spec.support = ReadSupport(*support, r.PointerTo("support"), problems, /*urdf=*/true);
  }
  r.Finish();
  if (problems->size() != before) return std::nullopt;
  spec.motions = motions;
  engine::ModelOrErrors built = engine::BuildFromUrdf(spec);
  if (auto* errors = std::get_if<std::vector<engine::ModelError>>(&built)) {
    AddModelErrors(*errors, pointer, "/robot/motions", problems);
    return std::nullopt;
  }
  for (const std::string& joint : spec.active_joints) {
    motor_sources->push_back(spec.motors.count(joint) != 0 ? "job" : "urdf_limit");
  }
  return std::get<engine::Model>(std::move(built));
}

// robot.support_phases: [{"until_s", "stance": "left" | "right" | "double"}, ...], placed into the
// model's support (engine/dynamics/support_schedule.h). That the last phase lasts the task
// through is a cross-field rule (DecodeJob).
void ReadSupportPhases(const Json& value, const std::string& pointer, engine::Model* model, Problems* problems) {
  if (!value.is_array()) {
    problems->Add(pointer, "type", "must be an array of phases, got " + internal::TypeName(value));
    return;
  }
  if (value.empty() || value.size() > 64) {
    problems->Add(pointer, "size", "must have 1 to 64 phases, got " + std::to_string(value.size()));
    return;
  }
  if (!model->support) {
    problems->Add(pointer, "no_support", "the robot has no support (foot) for a schedule to place");
    return;
  }
  if (model->support->other_foot_body < 0) {
    problems->Add(pointer, "unsupported",
                  "a support schedule needs a biped's second foot: the biped10 preset has one, a URDF robot names "
                  "it in support.other_foot_link, a planar chain has none");
    return;
  }
  const size_t before = problems->size();
  std::vector<engine::SupportPhaseSpec> specs;
  for (size_t k = 0; k < value.size(); ++k) {
    ObjectReader p(value[k], JoinPointer(pointer, k), problems);
    if (!p.ok()) continue;
    engine::SupportPhaseSpec spec;
    if (auto until = p.Number("until_s", true, kPositive, Bound{kMaxDuration_s * 10})) {
      spec.until_s = *until;
      if (!specs.empty() && !(spec.until_s > specs.back().until_s)) {
        problems->Add(p.PointerTo("until_s"), "order",
                      "phases must end in increasing order, got " + std::to_string(spec.until_s) + " s after " +
                          std::to_string(specs.back().until_s) + " s");
      }
    }
    if (auto stance = p.Enum("stance", true, {"left", "right", "double"})) {
      spec.stance = *stance == "left" ? engine::Stance::kLeft : *stance == "right" ? engine::Stance::kRight
                                                                                    : engine::Stance::kDouble;
    }
    p.Finish();
    specs.push_back(spec);
  }
  if (problems->size() != before) return;
  if (auto error = engine::PlaceSupportPhases(model, specs)) {
    const std::string at = error->phase < 0 ? pointer : JoinPointer(pointer, static_cast<size_t>(error->phase));
    problems->Add(at, "inconsistent", error->message);
  }
}

std::optional<engine::Model> ReadRobot(const Json& value, Problems* problems, std::string* label,
                                       std::vector<std::string>* motor_sources) {
  ObjectReader r(value, "/robot", problems);
  if (!r.ok()) return std::nullopt;
  const int sources = static_cast<int>(r.Has("preset")) + static_cast<int>(r.Has("planar_chain")) +
                      static_cast<int>(r.Has("urdf"));
  if (sources != 1) {
    problems->Add("/robot", "exclusive",
                  "must name exactly one of preset, planar_chain, urdf; got " +
                      std::to_string(sources));
    return std::nullopt;
  }
  std::optional<engine::Model> model;
  std::map<std::string, engine::JointMotion> motions;
  const size_t before = problems->size();
  if (const Json* m = r.Get("motions", false)) motions = ReadMotions(*m, r.PointerTo("motions"), problems);
  if (problems->size() != before) {
    r.Finish();
    return std::nullopt;
  }
  if (r.Has("preset")) {
    if (auto name = r.Enum("preset", true, engine::PresetNames())) {
      if (motions.empty()) {
        model = engine::BuildPreset(*name);
      } else {
        engine::ModelOrErrors built = engine::BuildPresetWithMotions(*name, motions);
        if (auto* errors = std::get_if<std::vector<engine::ModelError>>(&built)) {
          AddModelErrors(*errors, "/robot/preset", "/robot/motions", problems);
        } else {
          model = std::get<engine::Model>(std::move(built));
        }
      }
      *label = *name;
      if (model) motor_sources->assign(model->dof(), "preset");
    }
  } else if (const Json* chain = r.Get("planar_chain", false)) {
    if (!motions.empty()) {
      problems->Add("/robot/motions", "unsupported",
                    "a planar chain holds no joint a motion could drive: every link is active");
    } else {
      model = ReadPlanarChain(*chain, r.PointerTo("planar_chain"), problems);
      if (model) motor_sources->assign(model->dof(), "job");
    }
    *label = "planar_chain";
  } else if (const Json* urdf = r.Get("urdf", false)) {
    model = ReadUrdf(*urdf, r.PointerTo("urdf"), motions, problems, motor_sources);
    *label = "urdf";
  }
  if (const Json* phases = r.Get("support_phases", false)) {
    if (model) ReadSupportPhases(*phases, r.PointerTo("support_phases"), &*model, problems);
    if (problems->size() != before) model.reset();
  }
  r.Finish();
  return model;
}

// Reads the path; `dimension` receives 2 or 3 for Cartesian paths, the joint count otherwise.
std::optional<engine::Task> ReadPath(const Json& value, Problems* problems,
                                     std::vector<std::string>* point_pointers) {
  ObjectReader r(value, "/task/path", problems);
  if (!r.ok()) return std::nullopt;
  const size_t before = problems->size();
  auto type = r.Enum("type", true, {"linear", "circular", "waypoints", "joint"});
  engine::Task task;
  if (!type) {
    // Without a valid type the other keys cannot be judged; do not call them unknown.
    return std::nullopt;
  }
  auto read_points = [&](std::string_view key, bool joint) -> std::vector<Eigen::VectorXd> {
    std::vector<Eigen::VectorXd> points;
    const Json* list = r.Get(key, true);
    if (list == nullptr) return points;
    const std::string p = r.PointerTo(key);
    if (!list->is_array()) {
      problems->Add(p, "type", "must be an array of points, got " + internal::TypeName(*list));
      return points;
    }
    if (list->size() < 2 || list->size() > kMaxPoints) {
      problems->Add(p, "size", "must have 2 to " + std::to_string(kMaxPoints) + " points, got " +
                                   std::to_string(list->size()));
      return points;
    }
    for (size_t i = 0; i < list->size(); ++i) {
      const std::string item = JoinPointer(p, i);
      auto numbers = internal::AsNumbers((*list)[i], item, joint ? 1 : 2, joint ? kMaxLinks : 3,
                                         std::nullopt, std::nullopt, problems);
      if (!numbers) continue;
      Eigen::VectorXd v = Eigen::Map<Eigen::VectorXd>(numbers->data(), numbers->size());
      if (!points.empty() && v.size() != points.front().size()) {
        problems->Add(item, "size_mismatch",
                      "has " + std::to_string(v.size()) + " coordinates, the first point " +
                          std::to_string(points.front().size()));
        continue;
      }
      if (!points.empty() && (v - points.back()).norm() == 0.0) {
        problems->Add(item, "order", "repeats the previous point");
        continue;
      }
      points.push_back(v);
      point_pointers->push_back(item);
    }
    return points;
  };
  int dimension = 3;
  if (*type == "linear") {
    std::optional<Point> start, end;
    if (const Json* v = r.Get("start_m", true)) start = ReadPoint(*v, r.PointerTo("start_m"), problems);
    if (const Json* v = r.Get("end_m", true)) end = ReadPoint(*v, r.PointerTo("end_m"), problems);
    if (start && end) {
      if (start->dimension != end->dimension) {
        problems->Add(r.PointerTo("end_m"), "size_mismatch",
                      "has " + std::to_string(end->dimension) + " coordinates, start_m " +
                          std::to_string(start->dimension));
      } else if ((start->xyz - end->xyz).norm() == 0.0) {
        problems->Add(r.PointerTo("end_m"), "order", "must differ from start_m");
      }
      dimension = start->dimension;
      task.path = engine::Curve::Linear(start->xyz, end->xyz);
      point_pointers->push_back(r.PointerTo("start_m"));
      point_pointers->push_back(r.PointerTo("end_m"));
    }
  } else if (*type == "circular") {
    std::optional<Point> center;
    if (const Json* v = r.Get("center_m", true)) center = ReadPoint(*v, r.PointerTo("center_m"), problems);
    auto radius = r.Number("radius_m", true, kPositive);
    auto a0 = r.Number("start_angle_rad", true);
    auto a1 = r.Number("end_angle_rad", true);
    if (a0 && a1 && *a0 == *a1) {
      problems->Add(r.PointerTo("end_angle_rad"), "order", "must differ from start_angle_rad");
    }
    if (center && radius && a0 && a1) {
      dimension = center->dimension;
      task.path = engine::Curve::Circular(center->xyz, *radius, *a0, *a1);
      point_pointers->push_back(r.PointerTo("start_angle_rad"));
      point_pointers->push_back(r.PointerTo("end_angle_rad"));
    }
  } else if (*type == "waypoints") {
    auto points = read_points("points_m", false);
    if (problems->size() == before && points.size() >= 2) {
      dimension = static_cast<int>(points.front().size());
      std::vector<Eigen::VectorXd> xyz;
      for (const auto& p : points) {
        xyz.push_back(dimension == 2 ? Eigen::Vector3d(p[0], 0.0, p[1])
                                     : Eigen::Vector3d(p[0], p[1], p[2]));
      }
      task.path = engine::Curve::Spline(xyz);
      // Keep only the endpoints' pointers for the reachability check.
      *point_pointers = {point_pointers->front(), point_pointers->back()};
    }
  } else {
    task.space = engine::Task::Space::kJoint;
    auto points = read_points("points_rad", true);
    if (problems->size() == before && points.size() >= 2) task.path = engine::Curve::Spline(points);
  }
  r.Finish();
  if (problems->size() != before) return std::nullopt;
  if (task.space == engine::Task::Space::kCartesian && dimension == 2) {
    task.coordinates.position = {true, false, true};
  }
  return task;
}

// The task coordinates no active joint can move, in words ("along y", "about x"): their
// rows of the tool Jacobian vanish at every one of a few configurations spread over the joint
// ranges. A planar chain (every joint about y) cannot move its tool along y nor turn it about x
// or z; a path that fixes those would fail later as "singular at t = 0" with no hint why.
std::vector<std::string> CoordinatesNoJointMoves(const engine::Model& model, const engine::Task& task) {
  const int n = model.dof();
  engine::DynamicsData data(model);
  Eigen::Vector3d position;
  Eigen::Matrix3d rotation;
  Eigen::MatrixXd linear(3, n), angular(3, n);
  Eigen::Vector3d moves_linear = Eigen::Vector3d::Zero(), moves_angular = Eigen::Vector3d::Zero();
  for (int k = 0; k < 5; ++k) {
    Eigen::VectorXd q(n);
    for (int j = 0; j < n; ++j) {
      const double lo = std::max(model.q_lower_rad[j], -3.0), hi = std::min(model.q_upper_rad[j], 3.0);
      q[j] = lo + (hi - lo) * std::fmod(0.5 + 0.37 * (k + 1) * (j + 1), 1.0);  // spread, fixed
    }
    if (k == 0 && task.ik_seed_rad && task.ik_seed_rad->size() == n) q = *task.ik_seed_rad;
    engine::ComputeToolFrameJacobian(model, data, q, &position, &rotation, linear, angular);
    moves_linear = moves_linear.cwiseMax(linear.rowwise().norm());
    moves_angular = moves_angular.cwiseMax(angular.rowwise().norm());
  }
  std::vector<std::string> fixed;
  const char* axis[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    if (task.coordinates.position[i] && moves_linear[i] < 1e-12) fixed.push_back(std::string("along ") + axis[i]);
  }
  if (task.coordinates.orientation == engine::OrientationMode::kFull) {
    for (int i = 0; i < 3; ++i) {
      if (moves_angular[i] < 1e-12) fixed.push_back(std::string("about ") + axis[i]);
    }
  }
  return fixed;
}

void CheckEndpoints(const engine::Model& model, const engine::Task& task,
                    const std::vector<std::string>& point_pointers, Problems* problems) {
  if (task.space != engine::Task::Space::kCartesian || point_pointers.size() < 2) return;
  engine::InverseKinematics ik(model, task.coordinates);
  engine::CurveSample sample;
  const double s_values[] = {0.0, 1.0};
  for (int e = 0; e < 2; ++e) {
    task.path.Evaluate(s_values[e], &sample);
    const engine::ToolTarget target = task.TargetAt(s_values[e], sample.value);
    const Eigen::VectorXd* seed = (e == 0 && task.ik_seed_rad) ? &*task.ik_seed_rad : nullptr;
    engine::IkResult result = ik.SolveGlobal(target, seed);
    if (!result.converged()) {
      std::ostringstream text;
      text.precision(6);
      text << "the tool cannot reach (" << target.position_m.x() << ", ";
      if (task.coordinates.position[1]) text << target.position_m.y() << ", ";
      text << target.position_m.z() << ") m";
      if (task.coordinates.orientation == engine::OrientationMode::kFree) {
        text << " within the joint limits: the closest reachable point is " << result.residual_m
             << " m away";
      } else {
        text << " in the orientation task.orientation asks, within the joint limits: the closest "
             << "reachable pose is " << result.residual_m
             << " away (m, and the sine of the angle for the orientation)";
      }
      problems->Add(e == 0 ? point_pointers.front() : point_pointers.back(), "unreachable",
                    text.str());
    }
  }
}

}  // namespace

nlohmann::json ProblemsToJson(const std::vector<Problem>& problems) {
  nlohmann::json list = nlohmann::json::array();
  for (const Problem& p : problems) {
    list.push_back({{"pointer", p.pointer}, {"code", p.code}, {"message", p.message}});
  }
  return list;
}

DecodeResult DecodeJobText(std::string_view text, const JobLimits& limits) {
  nlohmann::json description;
  try {
    description = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    DecodeResult result;
    result.problems.push_back({"", "not_json", std::string("the job is not JSON: ") + e.what()});
    return result;
  }
  return DecodeJob(description, limits);
}

DecodeResult DecodeJob(const nlohmann::json& description, const JobLimits& limits) {
  Problems problems;
  DecodeResult result;
  ObjectReader top(description, "", &problems);
  if (!top.ok()) {
    result.problems = problems.list();
    return result;
  }
  Job job;
  job.description = description;
  top.Enum("schema", true, {std::string(kJobSchema)});
  if (auto name = top.String("name", false, kMaxNameLength)) job.name = *name;

  std::optional<engine::Model> model;
  if (const Json* robot = top.Get("robot", true)) model = ReadRobot(*robot, &problems, &job.robot_label, &job.motor_sources);
  if (const Json* payload_json = top.Get("payload", false)) {
    std::optional<engine::PayloadBody> payload = internal::ReadPayload(*payload_json, &problems);
    if (model && payload) model->tool.payload = *payload;
  }

  std::optional<engine::Task> task;
  std::vector<std::string> point_pointers;
  std::optional<std::vector<double>> ik_seed;
  const Json* redundancy = nullptr;
  if (const Json* task_json = top.Get("task", true)) {
    ObjectReader t(*task_json, "/task", &problems);
    if (const Json* path = t.Get("path", true)) task = ReadPath(*path, &problems, &point_pointers);
    if (const Json* orientation = t.Get("orientation", false)) {
      if (task && task->space == engine::Task::Space::kJoint) {
        problems.Add("/task/orientation", "exclusive",
                     "a joint path fixes every joint already; only a Cartesian path can hold the "
                     "tool's orientation");
      } else if (task) {
        internal::ReadOrientation(*orientation, &*task, &problems);
      }
    }
    auto law = t.Enum("time_law", true, {"cubic", "quintic"});
    auto duration = t.Number("duration_s", true, kPositive, Bound{kMaxDuration_s});
    ik_seed = t.Numbers("ik_seed_rad", false, 1, kMaxLinks);
    redundancy = t.Get("redundancy", false);
    t.Finish();
    if (task && law && duration) {
      task->time_law = *law == "cubic" ? engine::TimeLaw::kCubic : engine::TimeLaw::kQuintic;
      task->duration_s = *duration;
    } else {
      task.reset();
    }
  }

  std::optional<bool> zmp;
  std::optional<std::vector<double>> jerk;
  const Json* jerk_json = nullptr;
  if (const Json* constraints = top.Get("constraints", false)) {
    ObjectReader c(*constraints, "/constraints", &problems);
    if (auto v = c.Bool("torque_speed", false)) job.constraints.torque_speed = *v;
    if (auto v = c.Bool("joint_limits", false)) job.constraints.joint_limits = *v;
    zmp = c.Bool("zmp", false);
    internal::ReadConstraintModes(c, &job);
    if ((jerk_json = c.Get("jerk_max_rad_s3", false)) != nullptr) {
      if (jerk_json->is_array()) {
        jerk = internal::AsNumbers(*jerk_json, "/constraints/jerk_max_rad_s3", 1, kMaxLinks,
                                   kPositive, std::nullopt, &problems);
      } else if (auto limit = internal::AsNumber(*jerk_json, "/constraints/jerk_max_rad_s3", &problems)) {
        if (internal::InRange(*limit, kPositive, std::nullopt, "/constraints/jerk_max_rad_s3",
                              &problems)) {
          jerk = std::vector<double>{*limit};
        }
      }
    }
    c.Finish();
  }
  if (const Json* given = top.Get("given_path", false)) {
    ObjectReader g(*given, "/given_path", &problems);
    if (auto samples = g.Integer("samples", false, 11, 200001)) job.given_path.samples = *samples;
    g.Finish();
  }
  if (const Json* d = top.Get("discretization", false)) internal::ReadDiscretization(*d, limits, &job, &problems);
  if (const Json* s = top.Get("solver", false)) internal::ReadSolver(*s, limits, &job, &problems);
  if (const Json* v = top.Get("verification", false)) internal::ReadVerification(*v, &job, &problems);
  if (const Json* r = top.Get("refine", false)) internal::ReadRefine(*r, limits, &job, &problems);
  top.Finish();

  // Cross-field rules, once the parts they relate are valid.
  if (model) {
    const int n = model->dof();
    if (zmp.value_or(false) && !model->support) {
      problems.Add("/constraints/zmp", "no_support",
                   "the robot has no support (foot), so there is no ZMP constraint to apply");
    }
    job.constraints.zmp = zmp.value_or(model->support.has_value());
    if (!job.constraints.torque_speed && !job.constraints.zmp) {
      problems.Add("/constraints/torque_speed", "required",
                   "torque_speed or zmp must be on: no other constraint depends on the payload");
    }
    if (jerk) {
      if (jerk_json->is_array() && static_cast<int>(jerk->size()) != n) {
        problems.Add("/constraints/jerk_max_rad_s3", "size_mismatch",
                     "must have one entry per active joint (" + std::to_string(n) + "), got " +
                         std::to_string(jerk->size()));
      } else {
        job.constraints.jerk_max_rad_s3 =
            jerk_json->is_array() ? Eigen::Map<Eigen::VectorXd>(jerk->data(), n).eval()
                                  : Eigen::VectorXd::Constant(n, jerk->front());
      }
    }
    // Under the linear hold q''' is a function inside the intervals, computed from the dynamics'
    // state derivatives; with driven joints it would also need their explicit rate in time.
    if (job.constraints.jerk_max_rad_s3 && !model->driven.empty() &&
        (job.optimal.verify_options.hold == engine::TorqueHold::kLinear ||
         job.optimal.refine_ilp.transition.hold == engine::TorqueHold::kLinear)) {
      problems.Add("/constraints/jerk_max_rad_s3", "unsupported",
                   "jerk limits under the linear torque hold (verification.hold or refine.hold \"linear\") are "
                   "not supported with prescribed joint motions (robot.motions) yet; use the \"zoh\" hold");
    }
    for (size_t k = 0; k < job.optimal.starts.size(); ++k) {
      const engine::StartSpec& start = job.optimal.starts[k];
      if (start.kind == engine::StartKind::kExplicit && !start.samples_rad.empty() &&
          start.samples_rad.front().size() != n) {
        problems.Add(JoinPointer(JoinPointer("/solver/starts", k), "q_rad"), "size_mismatch",
                     "samples must have one angle per active joint (" + std::to_string(n) +
                         "), got " + std::to_string(start.samples_rad.front().size()));
      }
    }
    if (ik_seed) {
      if (static_cast<int>(ik_seed->size()) != n) {
        problems.Add("/task/ik_seed_rad", "size_mismatch",
                     "must have one entry per active joint (" + std::to_string(n) + "), got " +
                         std::to_string(ik_seed->size()));
      } else if (task) {
        task->ik_seed_rad = Eigen::Map<Eigen::VectorXd>(ik_seed->data(), n);
      }
    }
    if (task && model->support && !model->support->phases.empty() &&
        model->support->phases.back().until_s < task->duration_s) {
      const size_t last = model->support->phases.size() - 1;
      problems.Add(JoinPointer(JoinPointer("/robot/support_phases", last), "until_s"), "out_of_range",
                   "the last phase must last the task through: end at or after duration_s (" +
                       std::to_string(task->duration_s) + " s), got " +
                       std::to_string(model->support->phases.back().until_s) + " s");
    }
    std::vector<std::string> fixed;
    if (task && task->space == engine::Task::Space::kCartesian && problems.empty()) {
      fixed = CoordinatesNoJointMoves(*model, *task);
    }
    if (!fixed.empty()) {
      std::string list;
      for (const std::string& f : fixed) list += (list.empty() ? "" : ", ") + f;
      problems.Add("/task/path", "size_mismatch",
                   "the path fixes the tool " + list + ", which no active joint can move (a " +
                       "planar chain turns every joint about y, so its tool stays in the x-z "
                       "plane): leave those coordinates out ([x, z] points for a planar robot) "
                       "and give task.redundancy when the active joints outnumber what is left");
    } else if (task) {
      if (task->space == engine::Task::Space::kJoint) {
        if (task->path.dimension() != n) {
          for (const std::string& point : point_pointers) {
            problems.Add(point, "size_mismatch",
                         "must have one angle per active joint (" + std::to_string(n) + "), got " +
                             std::to_string(task->path.dimension()));
          }
        }
      } else if (redundancy != nullptr) {
        if (task->TaskDimension() >= n) {
          problems.Add("/task/redundancy", "size_mismatch",
                       "the task constrains " + std::to_string(task->TaskDimension()) +
                           " coordinates and the robot has " + std::to_string(n) +
                           " active joints: there is no redundancy to resolve");
        } else if (auto resolution = internal::ReadRedundancy(*redundancy, *model, &*task, &problems)) {
          job.redundancy_resolution = *resolution;
          if (problems.empty()) CheckEndpoints(*model, *task, point_pointers, &problems);
        }
      } else if (task->TaskDimension() != n) {
        problems.Add("/task/path", "size_mismatch",
                     "the path constrains " + std::to_string(task->TaskDimension()) +
                         " coordinates but the robot has " + std::to_string(n) +
                         " active joints; they must be equal ([x, z] points for 2 joints, "
                         "[x, y, z] for 3, plus 2 with a tool_axis orientation or 3 with a "
                         "fixed or slerp one" +
                         std::string(task->TaskDimension() < n ? "; or give task.redundancy to "
                                                                 "say how the extra joints move"
                                                               : "") + ")");
      } else if (problems.empty()) {
        CheckEndpoints(*model, *task, point_pointers, &problems);
      }
    }
  }

  if (!problems.empty()) {
    result.problems = problems.list();
    return result;
  }
  job.model = std::move(*model);
  job.task = std::move(*task);
  // The refinement runs alone once the starts are done: its intervals integrate on the threads
  // the starts had (the result does not depend on how many).
  job.optimal.refine_ilp.transition_threads = job.threads;
  std::string why;
  if (!job.model.IsValid(&why)) {
    result.problems.push_back({"/robot", "invalid_model", why});
    return result;
  }
  // The decoder checks every field above with its pointer; the engine's own rules must then hold.
  // Should one not, the job is refused here, not aborted in a worker.
  if (!job.given_path.IsValid(&why)) {
    result.problems.push_back({"/given_path", "invalid_options", why});
    return result;
  }
  if (job.optimal_enabled && !job.optimal.IsValid(&why)) {
    result.problems.push_back({"/solver", "invalid_options", why});
    return result;
  }
  result.job = std::move(job);
  return result;
}

}  // namespace dlcc::jobs
