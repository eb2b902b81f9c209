// Model files: round trip, shipped defaults, and every kind of malformed file
// rejected with a message naming the file and the field.
#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "padface/core/faps.h"
#include "padface/core/io.h"
#include "padface/core/model_files.h"
#include "test_support.h"

namespace padface {
namespace {

using Json = nlohmann::json;

Json DefaultTemplatesJson() { return Json::parse(ToJson(DefaultPepFapTemplates())); }
Json DefaultModelJson() { return Json::parse(ToJson(DefaultPadPepModel())); }

// Parses `j` as templates and expects a failure whose message names `field`
// and contains `what`.
void ExpectTemplatesRejected(const std::string& text, const std::string& field,
                             const std::string& what) {
  auto r = ParsePepFapTemplates(text, "bad.json");
  ASSERT_FALSE(r.ok()) << "accepted a file with a bad " << field;
  const std::string& m = r.error().message;
  EXPECT_EQ(m.rfind("bad.json: ", 0), 0u) << m;
  EXPECT_NE(m.find(field), std::string::npos) << "message does not name " << field << ": " << m;
  EXPECT_NE(m.find(what), std::string::npos) << m;
}

void ExpectModelRejected(const std::string& text, const std::string& field,
                         const std::string& what) {
  auto r = ParsePadPepModel(text, "bad.json");
  ASSERT_FALSE(r.ok()) << "accepted a file with a bad " << field;
  const std::string& m = r.error().message;
  EXPECT_EQ(m.rfind("bad.json: ", 0), 0u) << m;
  EXPECT_NE(m.find(field), std::string::npos) << "message does not name " << field << ": " << m;
  EXPECT_NE(m.find(what), std::string::npos) << m;
}

TEST(ModelFiles, ShippedFilesLoadAndRoundTrip) {
  auto t = LoadPepFapTemplates(test::SourceRoot() + "/models/pep_fap.json");
  ASSERT_TRUE(t.ok()) << t.error().message;
  auto m = LoadPadPepModel(test::SourceRoot() + "/models/pad_pep.json");
  ASSERT_TRUE(m.ok()) << m.error().message;
  // Serialising and parsing again gives the same values.
  auto t2 = ParsePepFapTemplates(ToJson(*t), "rt");
  ASSERT_TRUE(t2.ok());
  auto m2 = ParsePadPepModel(ToJson(*m), "rt");
  ASSERT_TRUE(m2.ok());
  for (int i = 0; i < kPepCount; ++i) {
    EXPECT_EQ(t2->by_pep[i].fmax, t->by_pep[i].fmax);
    EXPECT_EQ(t2->by_pep[i].alphas.size(), t->by_pep[i].alphas.size());
    EXPECT_EQ(m2->by_pep[i].b, m->by_pep[i].b);
    EXPECT_EQ(m2->by_pep[i].residual_sd, m->by_pep[i].residual_sd);
  }
  // The compiled-in defaults are the files in models/.
  EXPECT_EQ(ToJson(*t), ToJson(DefaultPepFapTemplates()));
  EXPECT_EQ(ToJson(*m), ToJson(DefaultPadPepModel()));
}

// Both the hand-designed templates and the calibrated ones (calibration
// pools the two sides).
void ExpectSymmetric(const PepFapTemplates& t) {
  for (const PepInfo& p : PepTable()) {
    if (p.mirror == p.id) {
      // A central PEP moves mirrored FAPs alike (the key's mirror by 1).
      const PepFapTemplate& c = t.by_pep[Index(p.id)];
      std::map<int, double> alpha{{c.key_fap, 1.0}};
      for (const FapAlpha& fa : c.alphas) alpha[fa.fap] = fa.alpha;
      for (const auto& [fap, a] : alpha) {
        const int m = FapTable(fap).mirror;
        if (m != 0 && alpha.count(m)) {
          EXPECT_EQ(a, alpha[m]) << p.code << " F" << fap;
        }
      }
      continue;
    }
    const PepFapTemplate& a = t.by_pep[Index(p.id)];
    const PepFapTemplate& b = t.by_pep[Index(p.mirror)];
    EXPECT_EQ(a.fmax, b.fmax) << p.code;
    EXPECT_EQ(FapTable(a.key_fap).mirror, b.key_fap) << p.code;
    ASSERT_EQ(a.alphas.size(), b.alphas.size()) << p.code;
    for (const FapAlpha& fa : a.alphas) {
      bool found = false;
      for (const FapAlpha& fb : b.alphas) {
        if (fb.fap == FapTable(fa.fap).mirror) {
          found = true;
          EXPECT_EQ(fa.alpha, fb.alpha) << p.code << " F" << fa.fap;
        }
      }
      EXPECT_TRUE(found) << p.code << " F" << fa.fap << " has no mirrored alpha";
    }
  }
}

TEST(ModelFiles, ShippedTemplatesAreSymmetricLeftRight) {
  ExpectSymmetric(DefaultPepFapTemplates());
  ExpectSymmetric(test::HandTemplates());
}

TEST(ModelFiles, MissingFileNamesThePath) {
  auto r = LoadPepFapTemplates("/nonexistent/pep_fap.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("/nonexistent/pep_fap.json"), std::string::npos);
}

TEST(ModelFiles, TemplatesRejectEveryKindOfError) {
  ExpectTemplatesRejected("{not json", "not valid JSON", "");
  ExpectTemplatesRejected("[1,2]", "top level", "object");
  ExpectTemplatesRejected("{\"x\": NaN}", "not valid JSON", "");
  Json j;
  j = DefaultTemplatesJson();
  j["schema"] = "padface.pad_pep";
  ExpectTemplatesRejected(j.dump(), "schema", "padface.pep_fap");
  j = DefaultTemplatesJson();
  j.erase("schema");
  ExpectTemplatesRejected(j.dump(), "schema", "missing");
  j = DefaultTemplatesJson();
  j["version"] = 2;
  ExpectTemplatesRejected(j.dump(), "version", "unsupported version 2");
  j = DefaultTemplatesJson();
  j["version"] = "1";
  ExpectTemplatesRejected(j.dump(), "version", "integer");
  j = DefaultTemplatesJson();
  j["extra"] = 1;
  ExpectTemplatesRejected(j.dump(), "extra", "unknown field");
  j = DefaultTemplatesJson();
  j.erase("templates");
  ExpectTemplatesRejected(j.dump(), "templates", "missing");
  j = DefaultTemplatesJson();
  j["templates"]["5.1"] = j["templates"]["3.1"];
  ExpectTemplatesRejected(j.dump(), "templates.5.1", "unknown PEP");
  j = DefaultTemplatesJson();
  j["templates"].erase("2.1R");
  ExpectTemplatesRejected(j.dump(), "templates.2.1R", "missing");
  j = DefaultTemplatesJson();
  j["templates"]["1.1L"]["key_fap"] = 99;
  ExpectTemplatesRejected(j.dump(), "templates.1.1L.key_fap", "unknown FAP 99");
  j = DefaultTemplatesJson();
  j["templates"]["1.1L"]["key_fap"] = 31;
  ExpectTemplatesRejected(j.dump(), "templates.1.1L.key_fap", "F33");
  j = DefaultTemplatesJson();
  j["templates"]["1.1L"]["key_fap"] = 33.5;
  ExpectTemplatesRejected(j.dump(), "templates.1.1L.key_fap", "integer");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["fmax"] = 0;
  ExpectTemplatesRejected(j.dump(), "templates.3.1.fmax", "non-zero");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["fmax"] = "big";
  ExpectTemplatesRejected(j.dump(), "templates.3.1.fmax", "expected a number");
  // JSON has no NaN or infinity literal; an overflowing number is rejected.
  Json big = DefaultTemplatesJson();
  big["templates"]["3.1"]["fmax"] = 12345.0;
  std::string inf_text = big.dump();
  const std::string fmax_key = "\"fmax\":12345.0";
  ASSERT_NE(inf_text.find(fmax_key), std::string::npos);
  inf_text.replace(inf_text.find(fmax_key), fmax_key.size(), "\"fmax\":-1e999");
  ExpectTemplatesRejected(inf_text, "not valid JSON", "overflow");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"].erase("fmax");
  ExpectTemplatesRejected(j.dump(), "templates.3.1.fmax", "missing");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["alpha"]["10"] = 1.5;
  ExpectTemplatesRejected(j.dump(), "templates.3.1.alpha.10", "[-1, 1]");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["alpha"]["77"] = 0.5;
  ExpectTemplatesRejected(j.dump(), "templates.3.1.alpha.77", "unknown FAP");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["alpha"]["abc"] = 0.5;
  ExpectTemplatesRejected(j.dump(), "templates.3.1.alpha.abc", "unknown FAP");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["alpha"]["33"] = 0.5;
  ExpectTemplatesRejected(j.dump(), "templates.3.1.alpha.33", "not in the FAP group");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["alpha"]["5"] = 0.5;
  ExpectTemplatesRejected(j.dump(), "templates.3.1.alpha.5", "key FAP");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["alpha"]["10"] = "x";
  ExpectTemplatesRejected(j.dump(), "templates.3.1.alpha.10", "expected a number");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["alpha"] = Json::array({1, 2});
  ExpectTemplatesRejected(j.dump(), "templates.3.1.alpha", "expected an object");
  j = DefaultTemplatesJson();
  j["templates"]["3.1"]["alhpa"] = Json::object();
  ExpectTemplatesRejected(j.dump(), "templates.3.1.alhpa", "unknown field");
}

TEST(ModelFiles, PadPepModelRejectsEveryKindOfError) {
  ExpectModelRejected("", "not valid JSON", "");
  Json j;
  j = DefaultModelJson();
  j["schema"] = "something";
  ExpectModelRejected(j.dump(), "schema", "padface.pad_pep");
  j = DefaultModelJson();
  j["version"] = 0;
  ExpectModelRejected(j.dump(), "version", "unsupported version 0");
  j = DefaultModelJson();
  j["order"] = 3;
  ExpectModelRejected(j.dump(), "order", "expected 1");
  j = DefaultModelJson();
  j.erase("order");
  ExpectModelRejected(j.dump(), "order", "missing");
  j = DefaultModelJson();
  j["peps"]["1.4L"] = j["peps"]["1.1L"];
  ExpectModelRejected(j.dump(), "peps.1.4L", "unknown PEP");
  j = DefaultModelJson();
  j["peps"].erase("4.2");
  ExpectModelRejected(j.dump(), "peps.4.2", "missing");
  j = DefaultModelJson();
  j["peps"]["3.2"]["b"] = Json::array({0.1, 0.2});
  ExpectModelRejected(j.dump(), "peps.3.2.b", "expected 3 numbers, got 2");
  j = DefaultModelJson();
  j["peps"]["3.2"]["a"] = 0.5;
  ExpectModelRejected(j.dump(), "peps.3.2.a", "expected an array");
  j = DefaultModelJson();
  j["peps"]["3.2"]["b"] = Json::array({0.1, "x", 0.3});
  ExpectModelRejected(j.dump(), "peps.3.2.b[1]", "expected a number");
  j = DefaultModelJson();
  j["peps"]["3.2"].erase("d");
  ExpectModelRejected(j.dump(), "peps.3.2.d", "missing");
  j = DefaultModelJson();
  j["peps"]["3.2"]["residual_sd"] = -0.1;
  ExpectModelRejected(j.dump(), "peps.3.2.residual_sd", "positive");
  j = DefaultModelJson();
  j["peps"]["3.2"]["residual_sd"] = 0;
  ExpectModelRejected(j.dump(), "peps.3.2.residual_sd", "positive");
  j = DefaultModelJson();
  j["order"] = 1;
  for (auto& [code, p] : j["peps"].items()) p["a"] = Json::array({0.0, 0.0, 0.0});
  j["peps"]["3.2"]["a"] = Json::array({0.1, 0.0, 0.0});
  ExpectModelRejected(j.dump(), "peps.3.2.a", "first-order");
  j = DefaultModelJson();
  j["pad_misfit_sd"] = Json::array({0.1, -0.2, 0.3});
  ExpectModelRejected(j.dump(), "pad_misfit_sd", ">= 0");
  j = DefaultModelJson();
  j["pad_misfit_sd"] = Json::array({0.1, 0.2});
  ExpectModelRejected(j.dump(), "pad_misfit_sd", "expected 3 numbers");
  j = DefaultModelJson();
  j["peps"]["3.2"]["bee"] = 1;
  ExpectModelRejected(j.dump(), "peps.3.2.bee", "unknown field");
}

// A model with a two-component category prior, as JSON.
Json ModelWithCategoryPrior() {
  PadPepModel m = DefaultPadPepModel();
  m.category_prior = {
      {"HAP", 0.6, {0.6, 0.4, 0.3}, {0.01, 0.002, 0, 0.002, 0.02, 0, 0, 0, 0.03}},
      {"SAD", 0.4, {-0.3, -0.1, -0.4}, {0.02, 0, 0, 0, 0.02, 0, 0, 0, 0.02}},
  };
  m.category_prior_misfit_sd = {0.1, 0.2, 0.3};
  return Json::parse(ToJson(m));
}

TEST(ModelFiles, CategoryPriorRoundTripsAndIsValidated) {
  const Json j = ModelWithCategoryPrior();
  auto m = ParsePadPepModel(j.dump(), "prior.json");
  ASSERT_TRUE(m.ok()) << m.error().message;
  ASSERT_EQ(m->category_prior.size(), 2u);
  EXPECT_EQ(m->category_prior[1].category, "SAD");
  EXPECT_DOUBLE_EQ(m->category_prior[0].weight, 0.6);
  EXPECT_DOUBLE_EQ(m->category_prior[0].mean[2], 0.3);
  EXPECT_DOUBLE_EQ(m->category_prior[0].covariance[3], 0.002);
  EXPECT_DOUBLE_EQ(m->category_prior_misfit_sd[2], 0.3);
  EXPECT_EQ(ToJson(*m), j.dump(2) + "\n");  // serialised again byte for byte
  // Without the field: no prior (older files still load).
  Json none = j;
  none.erase("category_prior");
  auto m0 = ParsePadPepModel(none.dump(), "none.json");
  ASSERT_TRUE(m0.ok());
  EXPECT_TRUE(m0->category_prior.empty());

  Json b = j;
  b["category_prior"]["components"][0]["weight"] = 0;
  ExpectModelRejected(b.dump(), "category_prior.components[0].weight", "> 0");
  b = j;
  b["category_prior"]["components"][1]["category"] = "HAP";
  ExpectModelRejected(b.dump(), "category_prior.components[1].category", "twice");
  b = j;
  b["category_prior"]["components"][1]["mean"] = Json::array({0.1, 1.5, 0});
  ExpectModelRejected(b.dump(), "category_prior.components[1].mean", "[-1, 1]");
  b = j;
  b["category_prior"]["components"][0]["covariance"][0][1] = 0.5;
  ExpectModelRejected(b.dump(), "category_prior.components[0].covariance", "symmetric");
  b = j;
  b["category_prior"]["components"][0]["covariance"][2][2] = -0.1;
  ExpectModelRejected(b.dump(), "category_prior.components[0].covariance", "positive definite");
  b = j;
  b["category_prior"]["components"][0]["covariance"][1] = Json::array({0.1, 0.2});
  ExpectModelRejected(b.dump(), "category_prior.components[0].covariance[1]", "expected 3 numbers");
  b = j;
  b["category_prior"]["components"] = Json::array();
  ExpectModelRejected(b.dump(), "category_prior.components", "non-empty");
  b = j;
  b["category_prior"].erase("pad_misfit_sd");
  ExpectModelRejected(b.dump(), "category_prior.pad_misfit_sd", "missing");
  // The optional category PEP offsets: absent, all zero (and not written);
  // present, read by PEP code and written again byte for byte.
  for (const CategoryPriorComponent& c : m->category_prior) {
    for (double v : c.pep_offset) EXPECT_EQ(v, 0.0);
  }
  Json off = j;
  off["category_prior"]["components"][1]["pep_offset"] = Json::object();
  for (const PepInfo& info : PepTable()) {
    off["category_prior"]["components"][1]["pep_offset"][std::string(info.code)] = 0.0;
  }
  off["category_prior"]["components"][1]["pep_offset"]["3.2"] = -0.25;
  auto mo = ParsePadPepModel(off.dump(), "offsets.json");
  ASSERT_TRUE(mo.ok()) << mo.error().message;
  EXPECT_DOUBLE_EQ(mo->category_prior[1].pep_offset[Index(PepId::k3_2)], -0.25);
  EXPECT_DOUBLE_EQ(mo->category_prior[1].pep_offset[Index(PepId::k1_1L)], 0.0);
  EXPECT_EQ(ToJson(*mo), off.dump(2) + "\n");
  b = off;
  b["category_prior"]["components"][1]["pep_offset"]["9.9"] = 0.1;
  ExpectModelRejected(b.dump(), "category_prior.components[1].pep_offset", "unknown PEP code '9.9'");
  b = off;
  b["category_prior"]["components"][1]["pep_offset"]["3.2"] = 3.0;
  ExpectModelRejected(b.dump(), "category_prior.components[1].pep_offset.3.2", "[-2, 2]");
  b = off;
  b["category_prior"]["components"][1]["pep_offset"] = Json::array({0.1});
  ExpectModelRejected(b.dump(), "category_prior.components[1].pep_offset", "expected an object");
  b = j;
  b["category_prior"]["components"][0]["colour"] = 1;
  ExpectModelRejected(b.dump(), "category_prior.components[0].colour", "unknown field");
}

TEST(ModelFiles, AtomicWriteReplacesWholeFile) {
  const std::string path = ::testing::TempDir() + "/padface_atomic.json";
  ASSERT_TRUE(WriteFileAtomic(path, "first").ok());
  ASSERT_TRUE(WriteFileAtomic(path, "second").ok());
  EXPECT_EQ(*ReadFile(path), "second");
  EXPECT_FALSE(WriteFileAtomic("/nonexistent-dir/x.json", "x").ok());
}

}  // namespace
}  // namespace padface
