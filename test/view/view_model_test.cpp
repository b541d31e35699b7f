// exc-view's frame and the daemon's EXC_GUIDANCE, in process: the design a grade command sets, the
// cut/fill's sign and value, the guidance message through the publisher's encoding, a guidance of
// another version refused, NaN as JSON null.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "exc/core/machine_config.hpp"
#include "exc/lcm/state_publisher.hpp"
#include "exc/lcm/transport.hpp"
#include "guidance.hpp"
#include "view_model.hpp"

namespace {

using exc::daemon::GuidanceFiller;

exc::lcm::TaskCommand grade_command(std::int64_t seq, double x, double z, double slope, double length) {
  exc::lcm::TaskCommand t;
  t.seq = seq;
  t.kind = exc::lcm::TaskKind::kGrade;
  t.num_params = 4;
  t.params[0] = x;
  t.params[1] = z;
  t.params[2] = slope;
  t.params[3] = length;
  return t;
}

exc::daemon::TaskStatus accepted() {
  exc::daemon::TaskStatus s;
  s.state = exc::daemon::TaskState::kAccepted;
  return s;
}

TEST(Guidance, AGradeSetsItsLineAndTheTipIsJudgedAgainstIt) {
  const exc::core::MachineConfig m =
      exc::core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  GuidanceFiller g(m);
  EXPECT_EQ(g.snapshot().design_kind, +exc::guidance_t::DESIGN_NONE);
  EXPECT_DOUBLE_EQ(g.snapshot().boom_m, m.arm.l1_m);
  EXPECT_DOUBLE_EQ(g.snapshot().workspace_x_max, m.limits.workspace.x_max_m);
  // A refused grade leaves no design.
  exc::daemon::TaskStatus refused;
  refused.state = exc::daemon::TaskState::kRejected;
  g.note_task(grade_command(5, 7.0, -2.0, 0.1, 3.0), refused);
  EXPECT_EQ(g.snapshot().design_kind, +exc::guidance_t::DESIGN_NONE);
  g.note_task(grade_command(6, 7.0, -2.0, 0.1, 3.0), accepted());
  const exc::lcm::GuidanceSnapshot& s = g.snapshot();
  ASSERT_EQ(s.design_kind, +exc::guidance_t::DESIGN_GRADE);
  EXPECT_EQ(s.design_task_seq, 6);
  ASSERT_EQ(s.design_points, 2);
  EXPECT_DOUBLE_EQ(s.design_x[1], 7.0 - 3.0 * std::cos(0.1));
  EXPECT_DOUBLE_EQ(s.design_z[1], -2.0 + 3.0 * std::sin(0.1));
  // 1 m towards the cab the line has risen tan(0.1) m: a tip 3 cm above it is +0.03 (cut).
  const double z_line = -2.0 + std::tan(0.1);
  EXPECT_NEAR(exc::daemon::cut_fill_m(s, 6.0, z_line + 0.03), 0.03, 1e-12);
  EXPECT_NEAR(exc::daemon::cut_fill_m(s, 6.0, z_line - 0.02), -0.02, 1e-12);
  EXPECT_TRUE(std::isnan(exc::daemon::cut_fill_m(s, 7.5, -2.0)));  // beyond the line's start
}

TEST(Guidance, PublishedOnItsChannelAndShownByTheView) {
  const exc::core::MachineConfig m =
      exc::core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  GuidanceFiller filler(m);
  filler.note_task(grade_command(9, 7.0, -2.05, 0.0, 3.0), accepted());
  exc::lcm::GuidanceSnapshot g = filler.snapshot();
  g.time_ns = 123;
  g.seq = 1;
  g.cut_fill_m = 0.0123;
  exc::lcm::InMemoryTransport bus;
  exc::view::ViewModel view;
  exc::lcm::subscribe_message<exc::guidance_t>(bus, exc::lcm::kGuidanceChannel,
                                               [&](const exc::guidance_t& msg) { view.on_guidance(msg, 0); });
  {
    exc::lcm::StatePublisher pub(bus);
    pub.start();
    ASSERT_TRUE(pub.try_publish(g));
    pub.stop();
    EXPECT_EQ(pub.counts().guidance_published, 1u);
  }
  bus.handle(0);
  ASSERT_TRUE(view.guidance().has_value());
  EXPECT_EQ(view.guidance()->version, +exc::guidance_t::GUIDANCE_VERSION);
  const nlohmann::json f = nlohmann::json::parse(view.frame_json(0));
  EXPECT_DOUBLE_EQ(f["guidance"]["cut_fill_m"].get<double>(), 0.0123);
  EXPECT_EQ(f["guidance"]["design"]["x"].size(), 2u);
  EXPECT_TRUE(f["guidance"]["bucket_target_rad"].is_null());  // NaN: no lock target
  EXPECT_TRUE(f["state"].is_null());                          // no EXC_STATE yet
  EXPECT_EQ(f["link"], "NONE");

  // A message of another version is not shown.
  exc::guidance_t other = *view.guidance();
  other.version = exc::guidance_t::GUIDANCE_VERSION + 1;
  other.seq = 2;
  other.time_ns = 456;
  other.cut_fill_m = 0.5;
  view.on_guidance(other, 0);
  EXPECT_EQ(view.guidance_refused(), 1u);
  EXPECT_DOUBLE_EQ(view.guidance()->cut_fill_m, 0.0123);
}

}  // namespace
