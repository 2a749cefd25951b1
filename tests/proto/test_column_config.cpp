// Tests of the ColumnConfig JSON codec: one test per error class (each checks the code AND the JSON
// path), the alternatives R_i_over_d / alpha, the round trip, and the shipped examples.
#include <gtest/gtest.h>

#include <fstream>
#include <initializer_list>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "proto/column_config.h"

namespace runout::proto {
namespace {

/// A JSON object built from raw value texts, so tests can write invalid values ("\"x\"", "1e400").
class Doc {
 public:
  Doc() = default;
  Doc(std::initializer_list<std::pair<const std::string, std::string>> fields) : fields_(fields) {}

  /// The smallest valid document: the required fields only.
  static Doc minimal() {
    return Doc{{"grain_model", "\"voronoi\""}, {"d_m", "0.002"}, {"R_i_m", "0.01"}, {"H_i_m", "0.02"}};
  }

  Doc& set(const std::string& key, const std::string& raw) {
    fields_[key] = raw;
    return *this;
  }
  Doc& erase(const std::string& key) {
    fields_.erase(key);
    return *this;
  }
  std::string text() const {
    std::string out = "{";
    for (const auto& [k, v] : fields_) {
      if (out.size() > 1) out += ", ";
      out += "\"" + k + "\": " + v;
    }
    return out + "}";
  }

 private:
  std::map<std::string, std::string> fields_;
};

/// Decodes and expects failure with this code and path; returns the error for further checks.
Error expectError(const std::string& text, ErrorCode code, const std::string& path) {
  Result<ColumnConfig> r = decodeColumnConfig(text);
  EXPECT_FALSE(r.ok()) << "decoded unexpectedly: " << text;
  if (r.ok()) return Error{};
  EXPECT_EQ(errorCodeName(r.error().code), errorCodeName(code)) << r.error().describe();
  EXPECT_EQ(r.error().path, path) << r.error().describe();
  return r.error();
}

ColumnConfig expectOk(const std::string& text) {
  Result<ColumnConfig> r = decodeColumnConfig(text);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().describe()) << "\n" << text;
  return r.ok() ? r.value() : ColumnConfig{};
}

void expectSameConfig(const ColumnConfig& a, const ColumnConfig& b) {
  EXPECT_EQ(a.grain_model, b.grain_model);
  EXPECT_EQ(a.contact_model, b.contact_model);
  EXPECT_EQ(a.d_m, b.d_m);
  EXPECT_EQ(a.R_i_m, b.R_i_m);
  EXPECT_EQ(a.H_i_m, b.H_i_m);
  EXPECT_EQ(a.kept_fraction, b.kept_fraction);
  EXPECT_EQ(a.regularity, b.regularity);
  EXPECT_EQ(a.sphero_radius_rel, b.sphero_radius_rel);
  EXPECT_EQ(a.polydispersity, b.polydispersity);
  EXPECT_EQ(a.density_kg_m3, b.density_kg_m3);
  EXPECT_EQ(a.restitution, b.restitution);
  EXPECT_EQ(a.k_n_N_m, b.k_n_N_m);
  EXPECT_EQ(a.k_t_ratio, b.k_t_ratio);
  EXPECT_EQ(a.mu_p, b.mu_p);
  EXPECT_EQ(a.mu_w, b.mu_w);
  EXPECT_EQ(a.mu_tube, b.mu_tube);
  EXPECT_EQ(a.mu_roll, b.mu_roll);
  EXPECT_EQ(a.dt_safety, b.dt_safety);
  EXPECT_EQ(a.skin_rel, b.skin_rel);
  EXPECT_EQ(a.stop_ke_fraction, b.stop_ke_fraction);
  EXPECT_EQ(a.stop_hold_s, b.stop_hold_s);
  EXPECT_EQ(a.t_max_s, b.t_max_s);
  EXPECT_EQ(a.settle_s, b.settle_s);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.max_grains, b.max_grains);
  EXPECT_EQ(a.series_interval_s, b.series_interval_s);
  EXPECT_EQ(a.snapshot_times_s, b.snapshot_times_s);
  EXPECT_EQ(a.final_snapshot, b.final_snapshot);
  EXPECT_EQ(a.contact_snapshot_s, b.contact_snapshot_s);
  EXPECT_EQ(a.correlation_t_s, b.correlation_t_s);
  EXPECT_EQ(a.runout_bin_rel, b.runout_bin_rel);
  EXPECT_EQ(a.runout_threshold, b.runout_threshold);
  EXPECT_EQ(a.alpha_eff_beta, b.alpha_eff_beta);
  EXPECT_EQ(a.results_h5, b.results_h5);
  EXPECT_EQ(a.sphere_build, b.sphere_build);
  EXPECT_EQ(a.floor, b.floor);
  EXPECT_EQ(a.conventions, b.conventions);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// --- valid documents ---------------------------------------------------------------------------------

TEST(ColumnConfigDecode, MinimalDocumentGetsTheHeaderDefaults) {
  const ColumnConfig c = expectOk(Doc::minimal().text());
  ColumnConfig expected;  // the header defaults; the minimal document repeats the required ones
  expectSameConfig(c, expected);
}

TEST(ColumnConfigDecode, AlternativeFormsGiveSiValues) {
  const ColumnConfig c = expectOk(Doc::minimal()
                                      .erase("R_i_m")
                                      .erase("H_i_m")
                                      .set("R_i_over_d", "5")
                                      .set("alpha", "2")
                                      .set("d_m", "0.003")
                                      .text());
  EXPECT_DOUBLE_EQ(c.R_i_m, 0.015);
  EXPECT_DOUBLE_EQ(c.H_i_m, 0.03);

  // Mixed: R_i_m with alpha, and R_i_over_d with H_i_m.
  const ColumnConfig m1 = expectOk(Doc::minimal().erase("H_i_m").set("alpha", "3").text());
  EXPECT_DOUBLE_EQ(m1.H_i_m, 0.03);
  const ColumnConfig m2 = expectOk(Doc::minimal().erase("R_i_m").set("R_i_over_d", "4").text());
  EXPECT_DOUBLE_EQ(m2.R_i_m, 0.008);
  EXPECT_DOUBLE_EQ(m2.H_i_m, 0.02);
}

TEST(ColumnConfigDecode, SphereModelAndOptionalFields) {
  const ColumnConfig c = expectOk(Doc::minimal()
                                      .set("grain_model", "\"sphere\"")
                                      .set("mu_roll", "0.2")
                                      .set("polydispersity", "0.5")
                                      .set("seed", "18446744073709551615")
                                      .set("max_grains", "1e6")
                                      .set("schema", "\"runout.column/1\"")
                                      .text());
  EXPECT_EQ(c.grain_model, GrainModel::kSphere);
  EXPECT_EQ(c.mu_roll, 0.2);
  EXPECT_EQ(c.polydispersity, 0.5);
  EXPECT_EQ(c.seed, 18446744073709551615ULL);
  EXPECT_EQ(c.max_grains, 1000000);
}

TEST(ColumnConfigDecode, InclusiveBoundsAreAccepted) {
  expectOk(
      Doc::minimal().set("restitution", "1").set("mu_p", "0").set("mu_w", "2").set("regularity", "0").text());
  expectOk(Doc::minimal().set("regularity", "1").set("k_t_ratio", "0").set("stop_hold_s", "10").text());
  expectOk(Doc::minimal()
               .set("density_kg_m3", "1")
               .set("kept_fraction", "1")
               .set("d_m", "1")
               .set("R_i_m", "1")
               .set("H_i_m", "1")
               .text());
  expectOk(Doc::minimal().erase("R_i_m").set("R_i_over_d", "1").text());
  // R_i / d = 1000 with a thin column (alpha small) so the grain estimate stays under max_grains.
  expectOk(Doc::minimal()
               .erase("R_i_m")
               .erase("H_i_m")
               .set("R_i_over_d", "1000")
               .set("alpha", "0.001")
               .set("max_grains", "10000000")
               .text());
}

// --- malformed documents ------------------------------------------------------------------------------

TEST(ColumnConfigErrors, MalformedJsonNamesTheBytePosition) {
  const Error e = expectError("{\"d_m\": }", ErrorCode::kParseError, "");
  EXPECT_NE(e.message.find("at byte 9"), std::string::npos) << e.message;

  const Error trailing = expectError(Doc::minimal().text() + " x", ErrorCode::kParseError, "");
  EXPECT_NE(trailing.message.find("at byte"), std::string::npos) << trailing.message;

  expectError("", ErrorCode::kParseError, "");
  expectError("{\"grain_model\": \"voronoi\", // comment\n}", ErrorCode::kParseError, "");
}

TEST(ColumnConfigErrors, TopLevelMustBeAnObject) {
  const Error e = expectError("[1, 2]", ErrorCode::kWrongType, "");
  EXPECT_NE(e.message.find("object"), std::string::npos) << e.message;
  expectError("42", ErrorCode::kWrongType, "");
  expectError("\"voronoi\"", ErrorCode::kWrongType, "");
  expectError("null", ErrorCode::kWrongType, "");
}

TEST(ColumnConfigErrors, DocumentSizeLimit) {
  std::string big = Doc::minimal().text();
  big.insert(big.size() - 1, std::string((1 << 20) + 1, ' '));
  const Error e = expectError(big, ErrorCode::kLimitExceeded, "");
  EXPECT_NE(e.message.find("1048576"), std::string::npos) << e.message;
}

// --- wrong JSON types -----------------------------------------------------------------------------------

TEST(ColumnConfigErrors, WrongTypeForANumber) {
  Error e = expectError(Doc::minimal().set("d_m", "\"0.002\"").text(), ErrorCode::kWrongType, "/d_m");
  EXPECT_EQ(e.message, "expected a number, got a string");
  e = expectError(Doc::minimal().set("mu_p", "true").text(), ErrorCode::kWrongType, "/mu_p");
  EXPECT_EQ(e.message, "expected a number, got true");
  expectError(Doc::minimal().set("restitution", "null").text(), ErrorCode::kWrongType, "/restitution");
  expectError(Doc::minimal().erase("H_i_m").set("alpha", "[2]").text(), ErrorCode::kWrongType, "/alpha");
  expectError(Doc::minimal().set("R_i_m", "{}").text(), ErrorCode::kWrongType, "/R_i_m");
}

TEST(ColumnConfigErrors, NumbersMustBeFinite) {
  const Error e =
      expectError(Doc::minimal().set("k_n_N_m", "1e400").text(), ErrorCode::kWrongType, "/k_n_N_m");
  EXPECT_NE(e.message.find("finite number"), std::string::npos) << e.message;
  expectError(Doc::minimal().set("density_kg_m3", "-1e999").text(), ErrorCode::kWrongType, "/density_kg_m3");
  // NaN and Infinity are not JSON at all.
  expectError(Doc::minimal().set("mu_p", "NaN").text(), ErrorCode::kParseError, "");
  expectError(Doc::minimal().set("mu_p", "Infinity").text(), ErrorCode::kParseError, "");
}

TEST(ColumnConfigErrors, WrongTypeForAString) {
  const Error e =
      expectError(Doc::minimal().set("grain_model", "1").text(), ErrorCode::kWrongType, "/grain_model");
  EXPECT_EQ(e.message, "expected a string, got 1");
  expectError(Doc::minimal().set("schema", "1").text(), ErrorCode::kWrongType, "/schema");
}

TEST(ColumnConfigErrors, WrongTypeForAnInteger) {
  Error e = expectError(Doc::minimal().set("seed", "1.5").text(), ErrorCode::kWrongType, "/seed");
  EXPECT_EQ(e.message, "expected an integer, got 1.5");
  expectError(Doc::minimal().set("seed", "\"1\"").text(), ErrorCode::kWrongType, "/seed");
  expectError(Doc::minimal().set("max_grains", "1000.5").text(), ErrorCode::kWrongType, "/max_grains");
  expectError(Doc::minimal().set("max_grains", "false").text(), ErrorCode::kWrongType, "/max_grains");
  // A float literal too large for a double to hold every integer is refused rather than rounded.
  expectError(Doc::minimal().set("seed", "1e17").text(), ErrorCode::kWrongType, "/seed");
}

TEST(ColumnConfigErrors, NegativeOrOversizedSeed) {
  Error e = expectError(Doc::minimal().set("seed", "-1").text(), ErrorCode::kOutOfRange, "/seed");
  EXPECT_EQ(e.message, "-1 is out of range; allowed [0, 18446744073709551615]");
  expectError(Doc::minimal().set("seed", "-3.0").text(), ErrorCode::kOutOfRange, "/seed");
  // One above the uint64 range: nlohmann reads it as a float beyond 2^53.
  expectError(Doc::minimal().set("seed", "18446744073709551616").text(), ErrorCode::kWrongType, "/seed");
}

// --- missing, unknown, duplicate and conflicting fields ---------------------------------------------------

TEST(ColumnConfigErrors, MissingRequiredFields) {
  Error e = expectError(Doc::minimal().erase("grain_model").text(), ErrorCode::kMissingField, "/grain_model");
  EXPECT_NE(e.message.find("missing"), std::string::npos);
  expectError(Doc::minimal().erase("d_m").text(), ErrorCode::kMissingField, "/d_m");
  e = expectError(Doc::minimal().erase("R_i_m").text(), ErrorCode::kMissingField, "/R_i_m");
  EXPECT_NE(e.message.find("/R_i_over_d"), std::string::npos) << e.message;
  e = expectError(Doc::minimal().erase("H_i_m").text(), ErrorCode::kMissingField, "/H_i_m");
  EXPECT_NE(e.message.find("/alpha"), std::string::npos) << e.message;
  expectError("{}", ErrorCode::kMissingField, "/grain_model");
}

TEST(ColumnConfigErrors, BothFormsOfRadiusOrHeight) {
  Error e =
      expectError(Doc::minimal().set("R_i_over_d", "5").text(), ErrorCode::kInvalidArgument, "/R_i_over_d");
  EXPECT_NE(e.message.find("/R_i_m"), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("/R_i_over_d"), std::string::npos) << e.message;
  e = expectError(Doc::minimal().set("alpha", "2").text(), ErrorCode::kInvalidArgument, "/alpha");
  EXPECT_NE(e.message.find("/H_i_m"), std::string::npos) << e.message;
}

TEST(ColumnConfigErrors, UnknownFieldSuggestsTheClosestKey) {
  Error e = expectError(Doc::minimal().set("mu_pp", "0.4").text(), ErrorCode::kUnknownField, "/mu_pp");
  EXPECT_EQ(e.describe(), "/mu_pp: unknown field; did you mean mu_p?");
  e = expectError(Doc::minimal().set("restitusion", "0.1").text(), ErrorCode::kUnknownField, "/restitusion");
  EXPECT_EQ(e.message, "unknown field; did you mean restitution?");
  e = expectError(Doc::minimal().set("desnity_kg_m3", "1").text(), ErrorCode::kUnknownField,
                  "/desnity_kg_m3");
  EXPECT_EQ(e.message, "unknown field; did you mean density_kg_m3?");
  e = expectError(Doc::minimal().set("density", "2650").text(), ErrorCode::kUnknownField, "/density");
  EXPECT_EQ(e.message, "unknown field; did you mean density_kg_m3?");
  e = expectError(Doc::minimal().set("e", "0.1").text(), ErrorCode::kUnknownField, "/e");
  EXPECT_EQ(e.message, "unknown field; did you mean restitution?");
  e = expectError(Doc::minimal().set("colour", "\"red\"").text(), ErrorCode::kUnknownField, "/colour");
  EXPECT_EQ(e.message, "unknown field");
  // JSON-pointer escaping of the key in the path (RFC 6901).
  expectError(Doc::minimal().set("a/b~c", "1").text(), ErrorCode::kUnknownField, "/a~1b~0c");
}

TEST(ColumnConfigErrors, DuplicateKey) {
  const std::string text =
      "{\"grain_model\": \"voronoi\", \"d_m\": 0.002, \"R_i_m\": 0.01, \"H_i_m\": 0.02, "
      "\"mu_p\": 0.4, \"mu_p\": 0.5}";
  expectError(text, ErrorCode::kInvalidArgument, "/mu_p");
}

TEST(ColumnConfigErrors, Schema) {
  expectOk(Doc::minimal().set("schema", "\"runout.column/1\"").text());
  const Error e = expectError(Doc::minimal().set("schema", "\"runout.column/2\"").text(),
                              ErrorCode::kInvalidArgument, "/schema");
  EXPECT_NE(e.message.find("runout.column/1"), std::string::npos) << e.message;
}

// --- ranges
// ---------------------------------------------------------------------------------------------------

TEST(ColumnConfigErrors, OutOfRangeMessageNamesTheInterval) {
  const Error e =
      expectError(Doc::minimal().set("restitution", "1.5").text(), ErrorCode::kOutOfRange, "/restitution");
  EXPECT_EQ(e.describe(), "/restitution: 1.5 is out of range; allowed (0, 1]");
  expectError(Doc::minimal().set("restitution", "0").text(), ErrorCode::kOutOfRange, "/restitution");
  expectError(Doc::minimal().set("restitution", "1.01").text(), ErrorCode::kOutOfRange, "/restitution");
}

TEST(ColumnConfigErrors, ZeroOrNegativeSizes) {
  for (const char* v : {"0", "-0.002", "1e-6", "1.5"}) {
    expectError(Doc::minimal().set("d_m", v).text(), ErrorCode::kOutOfRange, "/d_m");
  }
  for (const char* v : {"0", "-0.01", "100.5"}) {
    expectError(Doc::minimal().set("R_i_m", v).text(), ErrorCode::kOutOfRange, "/R_i_m");
  }
  for (const char* v : {"0", "-0.02", "1001"}) {
    expectError(Doc::minimal().set("H_i_m", v).text(), ErrorCode::kOutOfRange, "/H_i_m");
  }
  expectError(Doc::minimal().erase("R_i_m").set("R_i_over_d", "0.5").text(), ErrorCode::kOutOfRange,
              "/R_i_over_d");
  expectError(Doc::minimal().erase("R_i_m").set("R_i_over_d", "1000.5").text(), ErrorCode::kOutOfRange,
              "/R_i_over_d");
  expectError(Doc::minimal().erase("H_i_m").set("alpha", "0").text(), ErrorCode::kOutOfRange, "/alpha");
  expectError(Doc::minimal().erase("H_i_m").set("alpha", "-2").text(), ErrorCode::kOutOfRange, "/alpha");
  expectError(Doc::minimal().erase("H_i_m").set("alpha", "101").text(), ErrorCode::kOutOfRange, "/alpha");
}

TEST(ColumnConfigErrors, DerivedRatiosAreChecked) {
  // R_i_m smaller than one grain.
  Error e = expectError(Doc::minimal().set("R_i_m", "0.001").text(), ErrorCode::kOutOfRange, "/R_i_m");
  EXPECT_EQ(e.message, "R_i_m / d_m = 0.5 is out of range; allowed [1, 1000]");
  // R_i_over_d * d_m above 100 m.
  e = expectError(Doc::minimal().erase("R_i_m").set("d_m", "0.5").set("R_i_over_d", "300").text(),
                  ErrorCode::kOutOfRange, "/R_i_over_d");
  EXPECT_EQ(e.message, "R_i_over_d * d_m = 150 m is out of range; allowed (0, 100] m");
  // alpha * R_i_m above 1000 m, and H_i_m / R_i_m above 100.
  expectError(Doc::minimal().erase("H_i_m").set("R_i_m", "20").set("d_m", "1").set("alpha", "60").text(),
              ErrorCode::kOutOfRange, "/alpha");
  expectError(Doc::minimal().set("H_i_m", "1.5").text(), ErrorCode::kOutOfRange, "/H_i_m");
}

TEST(ColumnConfigErrors, OutOfRangeForMaterialAndControlFields) {
  const std::pair<const char*, const char*> cases[] = {
      {"mu_p", "-0.1"},          {"mu_w", "2.5"},          {"mu_tube", "-1"},
      {"mu_roll", "1.1"},        {"density_kg_m3", "0.5"}, {"density_kg_m3", "1e6"},
      {"k_n_N_m", "0"},          {"k_n_N_m", "2e12"},      {"k_t_ratio", "-0.5"},
      {"kept_fraction", "0"},    {"regularity", "1.5"},    {"sphero_radius_rel", "0.3"},
      {"polydispersity", "0.6"}, {"dt_safety", "0.31"},    {"skin_rel", "0"},
      {"stop_ke_fraction", "0"}, {"stop_hold_s", "-1"},    {"t_max_s", "0"},
      {"settle_s", "11"},        {"max_grains", "0"},      {"max_grains", "10000001"},
  };
  for (const auto& [key, value] : cases) {
    SCOPED_TRACE(std::string(key) + " = " + value);
    expectError(Doc::minimal().set(key, value).text(), ErrorCode::kOutOfRange, std::string("/") + key);
  }
  const Error e = expectError(Doc::minimal().set("mu_p", "-0.1").text(), ErrorCode::kOutOfRange, "/mu_p");
  EXPECT_EQ(e.message, "-0.1 is out of range; allowed [0, 2]");
}

TEST(ColumnConfigErrors, UnknownGrainModel) {
  const Error e = expectError(Doc::minimal().set("grain_model", "\"cube\"").text(), ErrorCode::kOutOfRange,
                              "/grain_model");
  EXPECT_NE(e.message.find("\"voronoi\" | \"sphere\""), std::string::npos) << e.message;
}

// The MechSys conventions are rules for feature springs: asked together with the patch law (which has
// none) they are refused at /conventions, not silently ignored; with feature_sum, or for spheres, they pass.
TEST(ColumnConfigChoices, MechsysConventionsNeedTheFeatureSum) {
  const Error e =
      expectError(Doc::minimal().set("conventions", "\"mechsys\"").set("contact_model", "\"patch\"").text(),
                  ErrorCode::kOutOfRange, "/conventions");
  EXPECT_NE(e.message.find("feature_sum"), std::string::npos) << e.message;
  EXPECT_EQ(
      expectOk(
          Doc::minimal().set("conventions", "\"mechsys\"").set("contact_model", "\"feature_sum\"").text())
          .conventions,
      Conventions::kMechsys);
  EXPECT_EQ(expectOk(Doc::minimal().set("conventions", "\"runout\"").set("contact_model", "\"patch\"").text())
                .contact_model,
            ContactModel::kPatch);
}

// The build and conventions choices (docs/engine.md 10.1, 11.1): defaults, each allowed
// value, and an error naming the field and the allowed values for anything else.
TEST(ColumnConfigChoices, DefaultsValuesAndErrors) {
  const ColumnConfig d = expectOk(Doc::minimal().text());
  EXPECT_EQ(d.sphere_build, SphereBuild::kPoured);
  EXPECT_EQ(d.conventions, Conventions::kRunout);
  EXPECT_EQ(expectOk(Doc::minimal().set("sphere_build", "\"lattice\"").text()).sphere_build,
            SphereBuild::kLattice);
  EXPECT_EQ(expectOk(Doc::minimal().set("sphere_build", "\"poured\"").text()).sphere_build,
            SphereBuild::kPoured);
  EXPECT_EQ(expectOk(Doc::minimal().set("conventions", "\"mechsys\"").text()).conventions,
            Conventions::kMechsys);
  struct Bad {
    const char* key;
    const char* allowed;
  };
  for (const Bad& b :
       {Bad{"sphere_build", "\"poured\" | \"lattice\""}, Bad{"conventions", "\"runout\" | \"mechsys\""}}) {
    const Error e = expectError(Doc::minimal().set(b.key, "\"other\"").text(), ErrorCode::kOutOfRange,
                                std::string("/") + b.key);
    EXPECT_NE(e.message.find(b.allowed), std::string::npos) << e.message;
    EXPECT_NE(e.message.find("\"other\""), std::string::npos) << e.message;
    const Error t =
        expectError(Doc::minimal().set(b.key, "1").text(), ErrorCode::kWrongType, std::string("/") + b.key);
    EXPECT_NE(t.message.find(b.allowed), std::string::npos) << t.message;
  }
}

// The floor (docs/engine.md 7.1): flat by default, rough for either grain model (a fixed layer of spheres
// under spheres and under Voronoi grains), a bad value refused with the field and the choices named; the
// canonical form names it only when rough (older keys unchanged).
TEST(ColumnConfigChoices, FloorDefaultsValuesErrorsAndCanonicalForm) {
  const Doc sphere = Doc::minimal().set("grain_model", "\"sphere\"");
  EXPECT_EQ(expectOk(sphere.text()).floor, Floor::kFlat);
  EXPECT_EQ(expectOk(Doc(sphere).set("floor", "\"flat\"").text()).floor, Floor::kFlat);
  const ColumnConfig rough = expectOk(Doc(sphere).set("floor", "\"rough\"").text());
  EXPECT_EQ(rough.floor, Floor::kRough);
  const Error bad =
      expectError(Doc(sphere).set("floor", "\"bumpy\"").text(), ErrorCode::kOutOfRange, "/floor");
  EXPECT_NE(bad.message.find("\"flat\" | \"rough\""), std::string::npos) << bad.message;
  EXPECT_NE(bad.message.find("\"bumpy\""), std::string::npos) << bad.message;
  expectError(Doc(sphere).set("floor", "true").text(), ErrorCode::kWrongType, "/floor");
  const ColumnConfig voronoi = expectOk(Doc::minimal().set("floor", "\"rough\"").text());
  EXPECT_EQ(voronoi.grain_model, GrainModel::kVoronoi);
  EXPECT_EQ(voronoi.floor, Floor::kRough);
  const std::string rv = encodeColumnConfig(voronoi);
  EXPECT_NE(rv.find("\"floor\":\"rough\""), std::string::npos) << rv;
  expectSameConfig(expectOk(rv), voronoi);
  expectError(Doc::minimal().set("floor", "\"bumpy\"").text(), ErrorCode::kOutOfRange, "/floor");
  EXPECT_EQ(expectOk(Doc::minimal().set("floor", "\"flat\"").text()).floor, Floor::kFlat);
  EXPECT_EQ(encodeColumnConfig(expectOk(sphere.text())).find("floor"), std::string::npos);
  const std::string r = encodeColumnConfig(rough);
  EXPECT_NE(r.find("\"floor\":\"rough\""), std::string::npos) << r;
  expectSameConfig(expectOk(r), rough);
}

// The canonical form (the cache key): a sphere config names its build, because the default build changed
// what a sphere config runs; Voronoi keys and the default conventions stay as they were.
TEST(ColumnConfigChoices, CanonicalFormNamesWhatChangesTheRun) {
  const std::string voronoi = encodeColumnConfig(expectOk(Doc::minimal().text()));
  EXPECT_EQ(voronoi.find("sphere_build"), std::string::npos) << voronoi;
  EXPECT_EQ(voronoi.find("conventions"), std::string::npos) << voronoi;
  const ColumnConfig sphere = expectOk(Doc::minimal().set("grain_model", "\"sphere\"").text());
  const std::string poured = encodeColumnConfig(sphere);
  EXPECT_NE(poured.find("\"sphere_build\":\"poured\""), std::string::npos) << poured;
  ColumnConfig lattice = sphere;
  lattice.sphere_build = SphereBuild::kLattice;
  EXPECT_NE(encodeColumnConfig(lattice), poured);
  ColumnConfig mechsys = sphere;
  mechsys.conventions = Conventions::kMechsys;
  const std::string m = encodeColumnConfig(mechsys);
  EXPECT_NE(m.find("\"conventions\":\"mechsys\""), std::string::npos) << m;
  expectSameConfig(expectOk(m), mechsys);
}

TEST(ColumnConfigErrors, OverMaxGrains) {
  // Voronoi: 0.8 * pi * R^2 H / d^3 with R = 50 d, H = 100 d -> 628319 grains.
  Doc voronoi = Doc::minimal().erase("R_i_m").erase("H_i_m").set("R_i_over_d", "50").set("alpha", "2");
  Error e = expectError(voronoi.text(), ErrorCode::kLimitExceeded, "/max_grains");
  EXPECT_NE(e.message.find("628319"), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("200000"), std::string::npos) << e.message;
  expectOk(voronoi.set("max_grains", "628319").text());
  // Spheres: 0.6 * pi R^2 H / (pi d^3 / 6) = 3.6 * 2500 * 100 = 900000.
  Doc sphere = voronoi.set("grain_model", "\"sphere\"");
  e = expectError(sphere.text(), ErrorCode::kLimitExceeded, "/max_grains");
  EXPECT_NE(e.message.find("900000"), std::string::npos) << e.message;
}

TEST(ColumnConfigErrors, ContactModelNamesTheFieldAndTheAllowedValues) {
  EXPECT_EQ(expectOk(Doc::minimal().text()).contact_model, ContactModel::kFeatureSum);
  EXPECT_EQ(expectOk(Doc::minimal().set("contact_model", "\"patch\"").text()).contact_model,
            ContactModel::kPatch);
  EXPECT_EQ(expectOk(Doc::minimal().set("contact_model", "\"feature_sum\"").text()).contact_model,
            ContactModel::kFeatureSum);
  const Error e = expectError(Doc::minimal().set("contact_model", "\"patches\"").text(),
                              ErrorCode::kOutOfRange, "/contact_model");
  EXPECT_EQ(e.message, "\"patches\" is out of range; allowed \"feature_sum\" | \"patch\"");
  expectError(Doc::minimal().set("contact_model", "1").text(), ErrorCode::kWrongType, "/contact_model");
}

// --- encoding
// -------------------------------------------------------------------------------------------------------

// The canonical form names contact_model only when it is not the default, so the encodings (and result
// cache keys) of configs written before the field existed do not change, and a patch run is a different job.
TEST(ColumnConfigEncode, ContactModelIsCanonicalOnlyWhenPatch) {
  const ColumnConfig f = expectOk(Doc::minimal().text());
  EXPECT_EQ(encodeColumnConfig(f).find("contact_model"), std::string::npos);
  const ColumnConfig p = expectOk(Doc::minimal().set("contact_model", "\"patch\"").text());
  const std::string text = encodeColumnConfig(p);
  EXPECT_NE(text.find("\"contact_model\":\"patch\""), std::string::npos) << text;
  EXPECT_NE(text, encodeColumnConfig(f));
  EXPECT_EQ(expectOk(text).contact_model, ContactModel::kPatch);
}

TEST(ColumnConfigEncode, RoundTripIsExact) {
  ColumnConfig c;
  c.grain_model = GrainModel::kSphere;
  c.d_m = 0.0023;
  c.R_i_m = 0.0117;
  c.H_i_m = 0.0331;
  c.kept_fraction = 0.7;
  c.regularity = 0.25;
  c.sphero_radius_rel = 0.1;
  c.polydispersity = 0.2;
  c.density_kg_m3 = 2500.5;
  c.restitution = 0.3;
  c.k_n_N_m = 1.0e5;
  c.k_t_ratio = 0.25;
  c.mu_p = 0.5;
  c.mu_w = 0.6;
  c.mu_tube = 0.1;
  c.mu_roll = 0.05;
  c.dt_safety = 0.1;
  c.skin_rel = 0.2;
  c.stop_ke_fraction = 1e-4;
  c.stop_hold_s = 0.1;
  c.t_max_s = 3.0;
  c.settle_s = 0.5;
  c.seed = 12345678901234567890ULL;
  c.max_grains = 123456;
  c.series_interval_s = 0.0025;
  c.snapshot_times_s = {0.0, 0.05, 0.1, 1.0 / 3.0};
  c.final_snapshot = false;
  c.contact_snapshot_s = 0.01;
  c.correlation_t_s = 0.05;
  c.runout_bin_rel = 0.5;
  c.runout_threshold = 0.1;
  c.alpha_eff_beta = 1.5;
  c.results_h5 = false;
  c.sphere_build = SphereBuild::kLattice;
  c.conventions = Conventions::kMechsys;
  const std::string text = encodeColumnConfig(c);
  const ColumnConfig back = expectOk(text);
  expectSameConfig(back, c);
  EXPECT_EQ(encodeColumnConfig(back), text);
}

TEST(ColumnConfigEncode, CanonicalFormHasSortedSiKeysOnly) {
  const ColumnConfig c =
      expectOk(Doc::minimal().erase("R_i_m").erase("H_i_m").set("R_i_over_d", "5").set("alpha", "2").text());
  const std::string text = encodeColumnConfig(c);
  EXPECT_EQ(text.find("R_i_over_d"), std::string::npos) << text;
  EXPECT_EQ(text.find("\"alpha\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"R_i_m\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"schema\":\"runout.column/1\""), std::string::npos) << text;
  // Sorted keys: "H_i_m" sorts before "R_i_m", which sorts before "d_m" (upper case first).
  EXPECT_LT(text.find("\"H_i_m\""), text.find("\"R_i_m\""));
  EXPECT_LT(text.find("\"R_i_m\""), text.find("\"d_m\""));
  expectSameConfig(expectOk(text), c);
}

// --- recording and analysis fields
// ----------------------------------------------------------------------------------

TEST(ColumnConfigRecording, DefaultsAndValidValues) {
  const ColumnConfig d = expectOk(Doc::minimal().text());
  EXPECT_EQ(d.series_interval_s, 0.005);
  EXPECT_TRUE(d.snapshot_times_s.empty());
  EXPECT_TRUE(d.final_snapshot);
  EXPECT_EQ(d.contact_snapshot_s, -1.0);
  EXPECT_EQ(d.correlation_t_s, -1.0);
  EXPECT_EQ(d.runout_bin_rel, 1.0);
  EXPECT_EQ(d.runout_threshold, 0.05);
  EXPECT_EQ(d.alpha_eff_beta, 2.0);
  EXPECT_TRUE(d.results_h5);

  const ColumnConfig c = expectOk(Doc::minimal()
                                      .set("t_max_s", "1")
                                      .set("series_interval_s", "0")
                                      .set("snapshot_times_s", "[0, 0.5, 1]")
                                      .set("final_snapshot", "false")
                                      .set("contact_snapshot_s", "0")
                                      .set("correlation_t_s", "1")
                                      .set("runout_bin_rel", "10")
                                      .set("runout_threshold", "0.5")
                                      .set("alpha_eff_beta", "0")
                                      .set("results_h5", "false")
                                      .text());
  EXPECT_EQ(c.series_interval_s, 0.0);
  EXPECT_EQ(c.snapshot_times_s, (std::vector<double>{0.0, 0.5, 1.0}));
  EXPECT_FALSE(c.final_snapshot);
  EXPECT_EQ(c.contact_snapshot_s, 0.0);
  EXPECT_EQ(c.correlation_t_s, 1.0);
  EXPECT_EQ(c.runout_bin_rel, 10.0);
  EXPECT_EQ(c.runout_threshold, 0.5);
  EXPECT_EQ(c.alpha_eff_beta, 0.0);
  EXPECT_FALSE(c.results_h5);
  expectSameConfig(expectOk(encodeColumnConfig(c)), c);
}

TEST(ColumnConfigRecording, TypesAndRangesNameThePath) {
  const Doc base = Doc::minimal().set("t_max_s", "1");
  expectError(Doc(base).set("series_interval_s", "-0.1").text(), ErrorCode::kOutOfRange,
              "/series_interval_s");
  expectError(Doc(base).set("series_interval_s", "\"x\"").text(), ErrorCode::kWrongType,
              "/series_interval_s");
  Error e = expectError(Doc(base).set("series_interval_s", "1e-7").text(), ErrorCode::kLimitExceeded,
                        "/series_interval_s");
  EXPECT_NE(e.message.find("samples"), std::string::npos) << e.message;

  expectError(Doc(base).set("snapshot_times_s", "0.1").text(), ErrorCode::kWrongType, "/snapshot_times_s");
  expectError(Doc(base).set("snapshot_times_s", "[0.1, \"a\"]").text(), ErrorCode::kWrongType,
              "/snapshot_times_s/1");
  e = expectError(Doc(base).set("snapshot_times_s", "[0.1, 1.5]").text(), ErrorCode::kOutOfRange,
                  "/snapshot_times_s/1");
  EXPECT_NE(e.message.find("[0, 1]"), std::string::npos) << e.message;
  expectError(Doc(base).set("snapshot_times_s", "[-0.1]").text(), ErrorCode::kOutOfRange,
              "/snapshot_times_s/0");
  e = expectError(Doc(base).set("snapshot_times_s", "[0.2, 0.2]").text(), ErrorCode::kOutOfRange,
                  "/snapshot_times_s/1");
  EXPECT_NE(e.message.find("increasing"), std::string::npos) << e.message;
  std::string many = "[";
  for (int k = 0; k < 1001; ++k) many += (k ? ", " : "") + std::to_string(k * 1e-4);
  many += "]";
  expectError(Doc(base).set("snapshot_times_s", many).text(), ErrorCode::kLimitExceeded, "/snapshot_times_s");

  expectError(Doc(base).set("final_snapshot", "1").text(), ErrorCode::kWrongType, "/final_snapshot");
  expectError(Doc(base).set("results_h5", "\"yes\"").text(), ErrorCode::kWrongType, "/results_h5");

  e = expectError(Doc(base).set("contact_snapshot_s", "-0.5").text(), ErrorCode::kOutOfRange,
                  "/contact_snapshot_s");
  EXPECT_NE(e.message.find("-1 (none) or [0, 1]"), std::string::npos) << e.message;
  expectError(Doc(base).set("contact_snapshot_s", "1.01").text(), ErrorCode::kOutOfRange,
              "/contact_snapshot_s");
  expectError(Doc(base).set("correlation_t_s", "2").text(), ErrorCode::kOutOfRange, "/correlation_t_s");
  expectError(Doc(base).set("correlation_t_s", "null").text(), ErrorCode::kWrongType, "/correlation_t_s");

  expectError(Doc(base).set("runout_bin_rel", "0").text(), ErrorCode::kOutOfRange, "/runout_bin_rel");
  expectError(Doc(base).set("runout_bin_rel", "10.5").text(), ErrorCode::kOutOfRange, "/runout_bin_rel");
  expectError(Doc(base).set("runout_threshold", "1").text(), ErrorCode::kOutOfRange, "/runout_threshold");
  expectError(Doc(base).set("runout_threshold", "0").text(), ErrorCode::kOutOfRange, "/runout_threshold");
  expectError(Doc(base).set("alpha_eff_beta", "-1").text(), ErrorCode::kOutOfRange, "/alpha_eff_beta");
  expectError(Doc(base).set("alpha_eff_beta", "10.5").text(), ErrorCode::kOutOfRange, "/alpha_eff_beta");

  e = expectError(Doc(base).set("snapshot", "[0.1]").text(), ErrorCode::kUnknownField, "/snapshot");
  EXPECT_NE(e.message.find("snapshot_times_s"), std::string::npos) << e.message;
}

// --- shipped examples
// -------------------------------------------------------------------------------------------------

TEST(ColumnConfigExamples, PaperScenesDecode) {
  const ColumnConfig v = expectOk(readFile(std::string(RUNOUT_SOURCE_DIR) + "/examples/column-voronoi.json"));
  EXPECT_EQ(v.grain_model, GrainModel::kVoronoi);
  EXPECT_DOUBLE_EQ(v.R_i_m, 0.01);
  EXPECT_DOUBLE_EQ(v.H_i_m, 0.02);
  EXPECT_EQ(v.mu_p, 0.4);
  EXPECT_EQ(v.mu_w, 0.4);
  EXPECT_EQ(v.restitution, 0.1);
  EXPECT_EQ(v.seed, 1u);

  const ColumnConfig s = expectOk(readFile(std::string(RUNOUT_SOURCE_DIR) + "/examples/column-sphere.json"));
  EXPECT_EQ(s.grain_model, GrainModel::kSphere);
  EXPECT_DOUBLE_EQ(s.R_i_m, 0.01);
  EXPECT_DOUBLE_EQ(s.H_i_m, 0.02);
  EXPECT_EQ(s.mu_roll, 0.1);
  EXPECT_EQ(s.density_kg_m3, 2650.0);
}

}  // namespace
}  // namespace runout::proto
