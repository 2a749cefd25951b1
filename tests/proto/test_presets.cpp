// Fidelity presets of the column config: a preset sets the speed knobs' defaults, explicit fields win,
// the canonical form round-trips, a bad name is refused naming /preset.
#include <gtest/gtest.h>

#include "proto/column_config.h"

namespace runout::proto {
namespace {

std::string config(const std::string& extra) {
  return R"({"schema": "runout.column/1", "grain_model": "voronoi", "d_m": 0.002, "R_i_over_d": 5, "alpha": 2)" +
         extra + "}";
}

TEST(Presets, DefaultIsStandardWithTheDocumentedValues) {
  auto c = decodeColumnConfig(config(""));
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->preset, Preset::kStandard);
  EXPECT_DOUBLE_EQ(c->dt_safety, 0.05);
  EXPECT_DOUBLE_EQ(c->stop_ke_fraction, 1e-5);
  EXPECT_DOUBLE_EQ(c->stop_hold_s, 0.05);
  auto s = decodeColumnConfig(config(R"(, "preset": "standard")"));
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(encodeColumnConfig(*s), encodeColumnConfig(*c));
}

TEST(Presets, DraftAndReferenceSetTheKnobs) {
  auto d = decodeColumnConfig(config(R"(, "preset": "draft")"));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->preset, Preset::kDraft);
  EXPECT_DOUBLE_EQ(d->dt_safety, 0.1);
  EXPECT_DOUBLE_EQ(d->stop_ke_fraction, 1e-4);
  EXPECT_DOUBLE_EQ(d->stop_hold_s, 0.02);
  EXPECT_DOUBLE_EQ(d->series_interval_s, 0.01);
  auto r = decodeColumnConfig(config(R"(, "preset": "reference")"));
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r->dt_safety, 0.025);
  EXPECT_DOUBLE_EQ(r->stop_ke_fraction, 1e-6);
  EXPECT_DOUBLE_EQ(r->stop_hold_s, 0.1);
}

TEST(Presets, ExplicitFieldsOverrideThePresetInAnyKeyOrder) {
  auto a =
      decodeColumnConfig(config(R"(, "dt_safety": 0.07, "preset": "draft", "series_interval_s": 0.002)"));
  ASSERT_TRUE(a.ok());
  EXPECT_DOUBLE_EQ(a->dt_safety, 0.07);
  EXPECT_DOUBLE_EQ(a->series_interval_s, 0.002);
  EXPECT_DOUBLE_EQ(a->stop_ke_fraction, 1e-4);  // still the preset's
}

TEST(Presets, CanonicalFormRoundTripsAndNamesThePreset) {
  auto a = decodeColumnConfig(config(R"(, "preset": "reference", "skin_rel": 0.1)"));
  ASSERT_TRUE(a.ok());
  const std::string canon = encodeColumnConfig(*a);
  EXPECT_NE(canon.find(R"("preset":"reference")"), std::string::npos) << canon;
  auto b = decodeColumnConfig(canon);
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(encodeColumnConfig(*b), canon);
}

TEST(Presets, BadNameOrTypeIsRefusedNamingTheField) {
  auto a = decodeColumnConfig(config(R"(, "preset": "fast")"));
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.error().path, "/preset");
  EXPECT_NE(a.error().message.find("\"draft\" | \"standard\" | \"reference\""), std::string::npos);
  auto b = decodeColumnConfig(config(R"(, "preset": 1)"));
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.error().code, ErrorCode::kWrongType);
  EXPECT_EQ(b.error().path, "/preset");
}

}  // namespace
}  // namespace runout::proto

namespace runout::proto {
namespace {

// Grain sleeping is a knob of its own, off in every preset until the table says otherwise.
TEST(Presets, SleepingIsOffInEveryPresetAndRangeChecked) {
  for (const char* p : {"draft", "standard", "reference"}) {
    auto c = decodeColumnConfig(config(std::string(R"(, "preset": ")") + p + "\""));
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->sleep_speed_rel, 0.0) << p;
  }
  auto on = decodeColumnConfig(config(R"(, "sleep_speed_rel": 0.001, "sleep_hold_s": 0.05)"));
  ASSERT_TRUE(on.ok()) << on.error().message;
  EXPECT_DOUBLE_EQ(on->sleep_speed_rel, 0.001);
  EXPECT_DOUBLE_EQ(on->sleep_hold_s, 0.05);
  auto back = decodeColumnConfig(encodeColumnConfig(*on));
  ASSERT_TRUE(back.ok());
  EXPECT_DOUBLE_EQ(back->sleep_speed_rel, 0.001);
  auto fast = decodeColumnConfig(config(R"(, "sleep_speed_rel": 0.5)"));
  ASSERT_FALSE(fast.ok());
  EXPECT_EQ(fast.error().path, "/sleep_speed_rel");
  EXPECT_NE(fast.error().message.find("0.1"), std::string::npos) << fast.error().message;
  auto zero = decodeColumnConfig(config(R"(, "sleep_hold_s": 0)"));
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().path, "/sleep_hold_s");
}

}  // namespace
}  // namespace runout::proto
