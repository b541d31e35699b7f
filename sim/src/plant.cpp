#include "exc/sim/plant.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace exc::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::array<const char*, kSensors> kSensorSite{"boom_sensor", "stick_sensor", "bucket_sensor",
                                                        "cab_sensor"};

// In-plane orientation of each sensor site relative to its link, chosen so that the site's x
// axis makes exactly the angle phi_i of sensors_from_joint_angles() (arm_model.cpp) with the
// horizontal: phi_1 = psi_1 + alpha_1, phi_2 = psi_2 - alpha_2, phi_3 = psi_3 + alpha_3.
double site_angle(const PlantConfig& c, int sensor) {
  switch (sensor) {
    case kBoomSensor:
      return c.sensors[kBoomSensor].alpha_rad;
    case kStickSensor:
      return -c.sensors[kStickSensor].alpha_rad;
    case kBucketSensor:
      return c.sensors[kBucketSensor].alpha_rad;
    default:
      return 0.0;
  }
}

JointRanges checked_ranges(const PlantConfig& c) {
  JointRanges r;
  std::string why;
  if (!compute_stroke_limits(c, r, why)) throw std::runtime_error(c.source_file + ": " + why);
  return r;
}

}  // namespace

std::string generate_mjcf(const PlantConfig& c, const JointRanges& r, bool visual) {
  const GeometryConfig& g = c.geometry;
  std::ostringstream x;
  x << std::setprecision(12);
  auto num = [](double v) {
    std::ostringstream o;
    o << std::setprecision(12) << v;
    return o.str();
  };
  auto p3 = [&](Vec2 v) {
    std::ostringstream o;
    o << std::setprecision(12) << v.x << " 0 " << v.z;
    return o.str();
  };
  auto inertial = [&](const LinkConfig& l) {
    std::ostringstream o;
    o << std::setprecision(12) << "<inertial pos=\"" << l.com_m.x << " 0 " << l.com_m.z << "\" mass=\""
      << l.mass_kg << "\" diaginertia=\"" << l.inertia_kgm2 << ' ' << l.inertia_kgm2 << ' ' << l.inertia_kgm2
      << "\"/>";
    return o.str();
  };
  auto sensor_site = [&](int i) {
    std::ostringstream o;
    o << std::setprecision(12) << "<site name=\"" << kSensorSite[i] << "\" pos=\""
      << p3(c.sensors[i].position_m) << "\" axisangle=\"0 -1 0 " << site_angle(c, i)
      << "\" size=\"0.06\" rgba=\"0.1 0.8 0.1 1\"/>";
    return o.str();
  };
  const Vec2 cw = g.boom_foot_world_m;
  const double soil_depth = 3.0;
  x << "<mujoco model=\"" << c.name << "\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "  <option timestep=\"" << c.timestep_s << "\" gravity=\"0 0 -9.81\" integrator=\"Euler\">\n"
    << "    <flag contact=\"disable\"/>\n  </option>\n"
    << "  <default><geom contype=\"0\" conaffinity=\"0\" rgba=\"0.9 0.7 0.1 1\"/>"
    << "<joint limited=\"true\" solreflimit=\"0.004 1\" damping=\"100\"/></default>\n"
    << "  <worldbody>\n";
  if (visual)
    x << "    <geom name=\"ground\" type=\"plane\" size=\"30 5 0.1\" rgba=\"0.5 0.5 0.5 1\"/>\n"
      << "    <geom name=\"soil\" type=\"box\" pos=\"" << cw.x + c.soil.x_min_m + 10.0 << " 0 "
      << c.soil.surface_z_m - soil_depth / 2 << "\" size=\"10 2 " << soil_depth / 2
      << "\" rgba=\"0.55 0.4 0.25 0.5\"/>\n"
      << "    <geom name=\"chassis\" type=\"box\" pos=\"" << cw.x - 1.0 << " 0 " << 0.5 * cw.z
      << "\" size=\"1.5 1.2 " << 0.5 * cw.z << "\" rgba=\"0.3 0.3 0.3 1\"/>\n";
  x << "    <site name=\"boom_cyl_base\" pos=\""
    << p3({cw.x + g.boom_cyl_base_m.x, cw.z + g.boom_cyl_base_m.z}) << "\"/>\n"
    << "    <site name=\"cab_sensor\" pos=\""
    << p3({cw.x + c.sensors[kCabSensor].position_m.x, cw.z + c.sensors[kCabSensor].position_m.z})
    << "\" size=\"0.06\"/>\n"
    << "    <body name=\"boom\" pos=\"" << p3(cw) << "\">\n"
    << "      <joint name=\"boom\" type=\"hinge\" axis=\"0 -1 0\" range=\"" << r.q_lower[0] << ' '
    << r.q_upper[0] << "\"/>\n"
    << "      " << inertial(c.links[kBoom]) << "\n"
    << (visual ? "      <geom type=\"capsule\" fromto=\"0 0 0 " + num(g.boom_length_m) +
                     " 0 0\" size=\"0.2\"/>\n"
               : std::string())
    << "      <site name=\"boom_cyl_rod\" pos=\"" << p3(g.boom_cyl_rod_m) << "\"/>\n"
    << "      <site name=\"stick_cyl_base\" pos=\"" << p3(g.stick_cyl_base_m) << "\"/>\n"
    << "      " << sensor_site(kBoomSensor) << "\n"
    << "      <body name=\"stick\" pos=\"" << g.boom_length_m << " 0 0\">\n"
    << "        <joint name=\"stick\" type=\"hinge\" axis=\"0 -1 0\" range=\"" << r.q_lower[1] << ' '
    << r.q_upper[1] << "\"/>\n"
    << "        " << inertial(c.links[kStick]) << "\n"
    << (visual ? "        <geom type=\"capsule\" fromto=\"" + num(g.stick_cyl_rod_m.x) + " 0 " +
                     num(g.stick_cyl_rod_m.z) + ' ' + num(g.stick_length_m) + " 0 0\" size=\"0.15\"/>\n"
               : std::string())
    << "        <site name=\"stick_cyl_rod\" pos=\"" << p3(g.stick_cyl_rod_m) << "\"/>\n"
    << (visual ? "        <site name=\"bucket_cyl_base\" pos=\"" + p3(g.bucket_cyl_base_m) + "\"/>\n" +
                     "        <site name=\"rocker_pivot\" pos=\"" + p3(g.rocker_pivot_m) + "\"/>\n"
               : std::string())
    << "        " << sensor_site(kStickSensor) << "\n"
    << "        <body name=\"bucket\" pos=\"" << g.stick_length_m << " 0 0\">\n"
    << "          <joint name=\"bucket\" type=\"hinge\" axis=\"0 -1 0\" range=\"" << r.q_lower[2] << ' '
    << r.q_upper[2] << "\"/>\n"
    << "          " << inertial(c.links[kBucket]) << "\n"
    << (visual ? "          <geom type=\"capsule\" fromto=\"0 0 0 " + num(g.bucket_tip_radius_m) +
                     " 0 0\" size=\"0.1\"/>\n"
               : std::string())
    << "          <site name=\"tip\" pos=\"" << g.bucket_tip_radius_m << " 0 0\" size=\"0.05\"/>\n"
    << "          " << sensor_site(kBucketSensor) << "\n"
    << "        </body>\n      </body>\n    </body>\n  </worldbody>\n"
    << "  <tendon>\n"
    << "    <spatial name=\"boom_cyl\" width=\"0.06\"><site site=\"boom_cyl_base\"/><site "
       "site=\"boom_cyl_rod\"/>"
    << "</spatial>\n"
    << "    <spatial name=\"stick_cyl\" width=\"0.06\"><site site=\"stick_cyl_base\"/><site "
       "site=\"stick_cyl_rod\"/>"
    << "</spatial>\n"
    << "  </tendon>\n"
    << "  <actuator>\n"
    << "    <motor name=\"boom_cyl\" tendon=\"boom_cyl\" gear=\"1\"/>\n"
    << "    <motor name=\"stick_cyl\" tendon=\"stick_cyl\" gear=\"1\"/>\n"
    << "  </actuator>\n";
  // The simulated model carries no sensors: Plant::measure_specific_forces() computes what these
  // accelerometers read, at a fraction of their cost.
  if (visual) {
    x << "  <sensor>\n";
    for (int i = 0; i < kSensors; ++i)
      x << "    <accelerometer name=\"" << kSensorSite[i] << "\" site=\"" << kSensorSite[i] << "\"/>\n";
    x << "  </sensor>\n";
  }
  x << "</mujoco>\n";
  return x.str();
}

Plant::Plant(PlantConfig config)
    : cfg_(std::move(config)), ranges_(checked_ranges(cfg_)), hyd_(cfg_, ranges_) {
  mjcf_ = generate_mjcf(cfg_, ranges_, true);
  // MuJoCo places every geom and site every step; the visual ones (no contacts, no inertia from
  // geoms, no reader) would cost a third of its kinematics, so the simulated model leaves them out.
  const std::string physics = generate_mjcf(cfg_, ranges_, false);
  link_local_ = bucket_link_local(cfg_.geometry);

  // Load from memory through a virtual file system (mjVFS is ~2 MB: keep it on the heap).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string fname = "plant.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), fname.c_str(), static_cast<int>(physics.size())) != 0)
    throw std::runtime_error("exc_sim: cannot create the MuJoCo VFS file");
  const int idx = mj_findFileVFS(vfs.get(), fname.c_str());
  std::memcpy(vfs->filedata[idx], physics.data(), physics.size());
  char err[1000] = "";
  m_ = mj_loadXML(fname.c_str(), vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  if (m_ == nullptr)
    throw std::runtime_error(cfg_.source_file + ": MuJoCo rejected the generated MJCF: " + err);
  d_ = mj_makeData(m_);
  step_ns_ = static_cast<std::int64_t>(std::llround(m_->opt.timestep * 1e9));
  for (int i = 0; i < kSensors; ++i) sensor_site_[i] = mj_name2id(m_, mjOBJ_SITE, kSensorSite[i]);
  // measure_specific_forces() propagates one hinge per body.
  for (int b = 1; b < m_->nbody; ++b)
    if (m_->body_dofnum[b] != 1)
      throw std::runtime_error(cfg_.source_file +
                               ": the generated model has a body without exactly one hinge");
  tip_site_ = mj_name2id(m_, mjOBJ_SITE, "tip");
  bucket_body_ = mj_name2id(m_, mjOBJ_BODY, "bucket");
  bucket_mass_kg_ = m_->body_mass[bucket_body_];
  for (int k = 0; k < 3; ++k) bucket_ipos_[k] = m_->body_ipos[3 * bucket_body_ + k];
  bucket_inertia_ = m_->body_inertia[3 * bucket_body_ + 1];  // diaginertia: all three equal
  if (cfg_.soil.model == SoilModel::kEarthmoving) {
    try {
      soil_ = std::make_unique<Soil>(cfg_.soil, cfg_.geometry.boom_foot_world_m.z);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(cfg_.source_file + ": " + e.what());
    }
  }
  set_bucket_load(0.0);
  set_pose(cfg_.initial_theta_rad);
}

Plant::~Plant() {
  if (d_ != nullptr) mj_deleteData(d_);
  if (m_ != nullptr) mj_deleteModel(m_);
}

void Plant::cylinder_kinematics(std::array<double, kJoints>& len, std::array<double, kJoints>& vel,
                                std::array<double, kJoints>& arm) const noexcept {
  for (int j = 0; j < kJoints; ++j) {
    const double q = d_->qpos[j];
    double l = 0.0, a = 0.0;
    if (!cylinder_length(cfg_.geometry, link_local_, j, q, l) ||
        !cylinder_moment_arm(cfg_.geometry, link_local_, j, q, a)) {
      // The range check at load time guarantees closure inside the stroke; outside it (joint-
      // limit overshoot by a hair) keep the stroke end.
      l = j == kBucket ? cfg_.cylinders[j].length_min_m : l;
      a = 0.0;
    }
    len[j] = l;
    arm[j] = a;
    vel[j] = a * d_->qvel[j];
  }
}

void Plant::set_pose(const std::array<double, kJoints>& theta_rad) noexcept {
  mj_resetData(m_, d_);
  for (int j = 0; j < kJoints; ++j) {
    const double q = theta_to_q(j, theta_rad[j]);
    const double margin = 1e-3;
    d_->qpos[j] = std::clamp(q, ranges_.q_lower[j] + margin, ranges_.q_upper[j] - margin);
  }
  mj_forward(m_, d_);
  measure_specific_forces();
  // Static hold: gravity's generalised force divided by each cylinder's moment arm.
  std::array<double, kJoints> len{}, vel{}, arm{}, force{};
  cylinder_kinematics(len, vel, arm);
  for (int j = 0; j < kJoints; ++j) force[j] = std::abs(arm[j]) > 1e-6 ? d_->qfrc_bias[j] / arm[j] : 0.0;
  hyd_.reset(len, force);
  hyd_.set_duty({0.0, 0.0, 0.0});
  soil_force_ = {0.0, 0.0};
  tip_depth_ = 0.0;
  if (soil_) soil_->forget_edge();
}

void Plant::set_bucket_load(double kg) noexcept {
  if (kg == applied_load_kg_) return;
  applied_load_kg_ = kg;
  // The load is a point mass at load_com_m in the bucket frame: the body's mass, centre of mass
  // and inertia about it (parallel axes, the arm plane's distance for every axis: the hinges all
  // turn about y) follow, so gravity and inertia reach the cylinders through MuJoCo's dynamics.
  const double mb = bucket_mass_kg_, ml = kg, m = mb + ml;
  const std::array<double, 3> cl{cfg_.soil.load_com_m.x, 0.0, cfg_.soil.load_com_m.z};
  std::array<double, 3> c{};
  for (int k = 0; k < 3; ++k) c[k] = (mb * bucket_ipos_[k] + ml * cl[k]) / m;
  auto d2 = [&](const std::array<double, 3>& p) {
    return (p[0] - c[0]) * (p[0] - c[0]) + (p[2] - c[2]) * (p[2] - c[2]);
  };
  const double inertia = bucket_inertia_ + mb * d2(bucket_ipos_) + ml * d2(cl);
  m_->body_mass[bucket_body_] = m;
  for (int k = 0; k < 3; ++k) {
    m_->body_ipos[3 * bucket_body_ + k] = c[k];
    m_->body_inertia[3 * bucket_body_ + k] = inertia;
  }
}

void Plant::reset_soil() noexcept {
  if (soil_) soil_->reset();
  set_bucket_load(0.0);
  soil_force_ = {0.0, 0.0};
  tip_depth_ = 0.0;
}

void Plant::apply_soil() noexcept {
  switch (cfg_.soil.model) {
    case SoilModel::kNone:
      soil_force_ = {0.0, 0.0};
      tip_depth_ = 0.0;
      return;
    case SoilModel::kTip:
      apply_tip_soil();
      return;
    case SoilModel::kEarthmoving:
      apply_earthmoving_soil();
      return;
  }
}

void Plant::apply_earthmoving_soil() noexcept {
  const Vec2 cw = cfg_.geometry.boom_foot_world_m;
  const mjtNum* tip = d_->site_xpos + 3 * tip_site_;
  mjtNum jacp[9];
  mj_jacSite(m_, d_, jacp, nullptr, tip_site_);
  EdgeState e;
  e.x_m = tip[0] - cw.x;
  e.z_m = tip[2] - cw.z;
  for (int k = 0; k < 3; ++k) {
    e.vx_m_s += jacp[0 * 3 + k] * d_->qvel[k];
    e.vz_m_s += jacp[2 * 3 + k] * d_->qvel[k];
  }
  // Theta = theta3 - theta1 - theta2 + pi with q1 = theta1, q2 = theta2 - pi, q3 = -theta3.
  e.bucket_angle_rad = -d_->qpos[0] - d_->qpos[1] - d_->qpos[2];
  e.blade_rad = e.bucket_angle_rad + cfg_.geometry.bucket_bottom_rad;
  // The body: the heel where the floor (from the edge, at bucket_bottom to the pin->tip line)
  // meets the back dropped square from the pin: floor length R cos(bottom).
  const mjtNum* g = d_->xpos + 3 * bucket_body_;
  const double floor = cfg_.geometry.bucket_tip_radius_m * std::cos(cfg_.geometry.bucket_bottom_rad);
  e.has_body = true;
  e.pin_x_m = g[0] - cw.x;
  e.pin_z_m = g[2] - cw.z;
  e.heel_x_m = e.x_m - floor * std::cos(e.blade_rad);
  e.heel_z_m = e.z_m + floor * std::sin(e.blade_rad);
  e.omega_rad_s = d_->qvel[0] + d_->qvel[1] + d_->qvel[2];
  const SoilStepResult r = soil_->step(e, m_->opt.timestep);
  tip_depth_ = r.depth_m;
  soil_force_ = r.force_n;
  set_bucket_load(soil_->load_kg());
  if (r.force_n[0] == 0.0 && r.force_n[1] == 0.0 && r.torque_y_nm == 0.0) return;
  const mjtNum f[3] = {r.force_n[0], 0.0, r.force_n[1]};
  const mjtNum t[3] = {0.0, r.torque_y_nm, 0.0};
  mjtNum point[3] = {tip[0], tip[1], tip[2]};
  mj_applyFT(m_, d_, f, t, point, bucket_body_, d_->qfrc_applied);
}

void Plant::apply_tip_soil() noexcept {
  const SoilConfig& s = cfg_.soil;
  const Vec2 cw = cfg_.geometry.boom_foot_world_m;
  const mjtNum* tip = d_->site_xpos + 3 * tip_site_;
  const double depth = s.surface_z_m - tip[2];
  tip_depth_ = depth;
  soil_force_ = {0.0, 0.0};
  if (depth <= 0.0 || tip[0] - cw.x < s.x_min_m) return;
  mjtNum jacp[9];
  mj_jacSite(m_, d_, jacp, nullptr, tip_site_);
  double vx = 0.0, vz = 0.0;
  for (int k = 0; k < 3; ++k) {
    vx += jacp[0 * 3 + k] * d_->qvel[k];
    vz += jacp[2 * 3 + k] * d_->qvel[k];
  }
  // Cutting resistance grows with depth and opposes the motion (saturated below 0.2 m/s), soil bears the
  // bucket up, and a viscous part damps. The force is explicit in MuJoCo's step, so the velocity saturation
  // (0.2 m/s) and the depth cap (the bucket height, 0.6 m) bound its effective damping to what a 1 ms step
  // integrates stably; a buried tip just meets the largest resistance.
  const double d = std::min(depth, 0.6);
  const double speed = std::hypot(vx, vz);
  const double cut = s.cutting_n_per_m * d / (speed + 0.2);
  const double fx = -cut * vx - s.damping_ns_per_m2 * d * vx;
  const double fz = -cut * vz - s.damping_ns_per_m2 * d * vz + s.bearing_n_per_m * d;
  soil_force_ = {fx, fz};
  const mjtNum f[3] = {fx, 0.0, fz};
  const mjtNum t[3] = {0.0, 0.0, 0.0};
  mjtNum point[3] = {tip[0], tip[1], tip[2]};
  mj_applyFT(m_, d_, f, t, point, bucket_body_, d_->qfrc_applied);
}

void Plant::step() noexcept {
  std::array<double, kJoints> len{}, vel{}, arm{};
  cylinder_kinematics(len, vel, arm);
  hyd_.step(m_->opt.timestep, len, vel);
  d_->ctrl[0] = hyd_.force(kBoom);
  d_->ctrl[1] = hyd_.force(kStick);
  mju_zero(d_->qfrc_applied, m_->nv);
  d_->qfrc_applied[kBucket] = hyd_.force(kBucket) * arm[kBucket];
  apply_soil();
  // mj_step (MuJoCo 2.2, Euler) is these four calls then mj_Euler; the accelerometers are read
  // between them, where MuJoCo's own sensor stage read them: the state the step integrates from.
  mj_checkPos(m_, d_);
  mj_checkVel(m_, d_);
  mj_forward(m_, d_);
  mj_checkAcc(m_, d_);
  measure_specific_forces();
  mj_Euler(m_, d_);
  time_ns_ += step_ns_;
}

void Plant::measure_specific_forces() noexcept {
  // What MuJoCo 2.2's accelerometer sensors give (mj_sensorAcc: mj_rnePostConstraint, then
  // mj_objectAcceleration at each site), written out with MuJoCo's own expressions in its order
  // of operations (mju_scl, mju_add, mju_transformSpatial, mju_rotVecMatT, mju_cross), so the same
  // bits: the plant's experiments give byte-identical figures with either. Two parts of that
  // stage are left out, and they were most of its cost: mj_rnePostConstraint's external and
  // internal body forces (cfrc_ext, cfrc_int), which no accelerometer reads, and the rotation of
  // the site's angular acceleration, which an accelerometer does not report.
  mjtNum* cacc = d_->cacc;
  for (int k = 0; k < 3; ++k) cacc[k] = 0.0;
  for (int k = 0; k < 3; ++k)
    cacc[3 + k] = (m_->opt.disableflags & mjDSBL_GRAVITY) == 0 ? m_->opt.gravity[k] * -1 : 0.0;
  for (int b = 1; b < m_->nbody; ++b) {
    // cacc = cacc_parent + cdof_dot qvel + cdof qacc (one dof per body, checked at load).
    const int dof = m_->body_dofadr[b];
    const mjtNum* parent = cacc + 6 * m_->body_parentid[b];
    const mjtNum* cdof_dot = d_->cdof_dot + 6 * dof;
    const mjtNum* cdof = d_->cdof + 6 * dof;
    const mjtNum qv = d_->qvel[dof], qa = d_->qacc[dof];
    mjtNum* a = cacc + 6 * b;
    for (int k = 0; k < 6; ++k) a[k] = parent[k] + cdof_dot[k] * qv;
    for (int k = 0; k < 6; ++k) a[k] += cdof[k] * qa;
  }
  // mju_cross(res, u, v) and mju_rotVecMatT(res, v, R): res = R^T v, summed left to right.
  auto cross = [](const mjtNum* u, const mjtNum* v, mjtNum* res) {
    res[0] = u[1] * v[2] - u[2] * v[1];
    res[1] = u[2] * v[0] - u[0] * v[2];
    res[2] = u[0] * v[1] - u[1] * v[0];
  };
  auto rot_t = [](const mjtNum* r, const mjtNum* v, mjtNum* res) {
    res[0] = r[0] * v[0] + r[3] * v[1] + r[6] * v[2];
    res[1] = r[1] * v[0] + r[4] * v[1] + r[7] * v[2];
    res[2] = r[2] * v[0] + r[5] * v[1] + r[8] * v[2];
  };
  for (int i = 0; i < kSensors; ++i) {
    const int site = sensor_site_[i];
    const int body = m_->site_bodyid[site];
    const mjtNum* pos = d_->site_xpos + 3 * site;
    const mjtNum* com = d_->subtree_com + 3 * m_->body_rootid[body];
    const mjtNum* rot = d_->site_xmat + 9 * site;
    const mjtNum dif[3] = {pos[0] - com[0], pos[1] - com[1], pos[2] - com[2]};
    // mju_transformSpatial(motion, no force): the translational part moves to the site, then
    // both parts rotate into the site frame.
    auto at_site = [&](const mjtNum* motion, mjtNum* rot_part, mjtNum* tran_part) {
      mjtNum c[3], tran[3];
      cross(dif, motion, c);
      for (int k = 0; k < 3; ++k) tran[k] = motion[3 + k] - c[k];
      if (rot_part != nullptr) rot_t(rot, motion, rot_part);
      rot_t(rot, tran, tran_part);
    };
    mjtNum w[3], v[3], acc[3], correction[3];
    at_site(d_->cvel + 6 * body, w, v);
    at_site(cacc + 6 * body, nullptr, acc);
    // The translational acceleration of the moving site: + omega x v.
    cross(w, v, correction);
    specific_force_[i] = {acc[0] + correction[0], acc[1] + correction[1], acc[2] + correction[2]};
  }
}

exc::core::JointLimits Plant::joint_limits() const noexcept {
  exc::core::JointLimits l;
  for (int j = 0; j < kJoints; ++j) {
    const double a = q_to_theta(j, ranges_.q_lower[j]), b = q_to_theta(j, ranges_.q_upper[j]);
    l.lower[j] = std::min(a, b);
    l.upper[j] = std::max(a, b);
  }
  return l;
}

std::array<double, kJoints> Plant::theta() const noexcept {
  return {q_to_theta(0, d_->qpos[0]), q_to_theta(1, d_->qpos[1]), q_to_theta(2, d_->qpos[2])};
}

std::array<double, kJoints> Plant::omega() const noexcept {
  return {d_->qvel[0], d_->qvel[1], -d_->qvel[2]};
}

std::array<double, 3> Plant::specific_force(int sensor) const noexcept {
  return specific_force_[sensor];
}

std::array<double, 3> Plant::static_specific_force(int sensor) const noexcept {
  // site_xmat is row-major with the site axes as columns: gravity in the site frame is the third
  // row (world z expressed in the site axes) times 9.81.
  const mjtNum* r = d_->site_xmat + 9 * sensor_site_[sensor];
  const double g = -m_->opt.gravity[2];
  return {r[6] * g, r[7] * g, r[8] * g};
}

std::array<double, 2> Plant::frame_origin_s0(int which) const noexcept {
  const Vec2 cw = cfg_.geometry.boom_foot_world_m;
  const mjtNum* p = which < 3 ? d_->xpos + 3 * (which + 1) : d_->site_xpos + 3 * tip_site_;
  return {p[0] - cw.x, p[2] - cw.z};
}

double Plant::tendon_length(int joint) const noexcept {
  return d_->ten_length[joint];
}

Truth Plant::truth() const noexcept {
  Truth t;
  t.time_ns = time_ns_;
  t.theta_rad = theta();
  t.omega_rad_s = omega();
  t.stick_end_m = frame_origin_s0(2);
  t.tip_m = frame_origin_s0(3);
  t.bucket_angle_rad = std::remainder(t.theta_rad[2] - t.theta_rad[0] - t.theta_rad[1] + kPi, 2.0 * kPi);
  const Vec2 cw = cfg_.geometry.boom_foot_world_m;
  t.soil_surface_z_m = cfg_.soil.surface_z_m - cw.z;
  t.soil_x_min_m = cfg_.soil.x_min_m;
  if (soil_) {
    t.soil_surface_z_m = soil_->surface_z(t.tip_m[0]);
    t.bucket_load_kg = soil_->load_kg();
    t.bucket_fill_m3 = soil_->load_m3();
    t.bucket_fill_fraction = soil_->fill_fraction();
    t.soil_mass_kg = soil_->material_mass_kg();
    soil_->sample_profile(t.soil_profile_z_m, t.soil_profile_x0_m, t.soil_profile_dx_m);
  }
  t.tip_depth_m = tip_depth_;
  t.soil_force_n = soil_force_;
  std::array<double, kJoints> len{}, vel{}, arm{};
  cylinder_kinematics(len, vel, arm);
  for (int j = 0; j < kJoints; ++j) {
    const ValveCylinderState& s = hyd_.state(j);
    t.duty[j] = s.duty;
    t.spool[j] = s.spool;
    t.p_a_pa[j] = s.p_a_pa;
    t.p_b_pa[j] = s.p_b_pa;
    t.cylinder_length_m[j] = len[j];
    t.cylinder_force_n[j] = s.force_n;
  }
  t.pump_pressure_pa = hyd_.pump_pressure_pa();
  t.pump_flow_m3_s = hyd_.pump_flow_m3_s();
  t.flow_share = hyd_.flow_share();
  return t;
}

exc::core::ArmParameters Plant::true_arm_parameters() const noexcept {
  exc::core::ArmParameters p;
  const auto& s = cfg_.sensors;
  p.l1_m = cfg_.geometry.boom_length_m;
  p.l2_m = cfg_.geometry.stick_length_m;
  // phi_i(read) = phi_i(true) + bias_i; Eq. (1) differences the cab reading, so its bias moves
  // into every alpha (read phi_i = true phi_i + b_i in Eq. (1): alpha1 = a1 + b1 - b4, alpha2 = a2 - b2 + b4,
  // alpha3 = a3 + b3 - b4).
  const double b4 = s[kCabSensor].bias_rad;
  p.alpha1_rad = s[kBoomSensor].alpha_rad + s[kBoomSensor].bias_rad - b4;
  p.alpha2_rad = s[kStickSensor].alpha_rad - s[kStickSensor].bias_rad + b4;
  p.alpha3_rad = s[kBucketSensor].alpha_rad + s[kBucketSensor].bias_rad - b4;
  p.bucket_tip_m = cfg_.geometry.bucket_tip_radius_m;
  p.bucket_bottom_rad = cfg_.geometry.bucket_bottom_rad;
  return p;
}

}  // namespace exc::sim
