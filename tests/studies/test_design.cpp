#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "common/error.hpp"
#include "studies/design.hpp"

namespace vdvp::studies {
namespace {

namespace fs = std::filesystem;

TEST(Linspace, EndsExactAndEquallySpaced) {
  const auto v = linspace(600, 5500, 4);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0], 600);
  EXPECT_EQ(v[3], 5500);
  EXPECT_NEAR(v[1] - v[0], 4900.0 / 3, 1e-9);
  EXPECT_NEAR(v[2] - v[1], 4900.0 / 3, 1e-9);
  EXPECT_EQ(linspace(0.2, 1.0, 5).back(), 1.0);
}

TEST(FullFactorial, CountAndOrderFirstFactorSlowest) {
  const Points p = full_factorial({{1, 2}, {10, 20, 30}, {100, 200}});
  ASSERT_EQ(p.size(), 12u);
  EXPECT_EQ(p[0], (std::vector<double>{1, 10, 100}));
  EXPECT_EQ(p[1], (std::vector<double>{1, 10, 200}));
  EXPECT_EQ(p[2], (std::vector<double>{1, 20, 100}));
  EXPECT_EQ(p[6], (std::vector<double>{2, 10, 100}));
  EXPECT_EQ(p[11], (std::vector<double>{2, 30, 200}));
  std::set<std::vector<double>> unique(p.begin(), p.end());
  EXPECT_EQ(unique.size(), 12u);
  EXPECT_EQ(full_factorial({{4, 5, 6}}).size(), 3u);
}

const std::vector<Range> kBox = {{600, 5500}, {5, 18}, {0.2, 1.0}};

TEST(LatinHypercube, CountBoundsAndStratification) {
  for (int64_t n : {1, 2, 7, 64, 1000}) {
    const Points p = latin_hypercube(kBox, n, 12345);
    ASSERT_EQ(p.size(), static_cast<size_t>(n));
    for (size_t f = 0; f < kBox.size(); ++f) {
      std::vector<int> in_stratum(n, 0);
      for (const auto& point : p) {
        ASSERT_EQ(point.size(), kBox.size());
        const double x = point[f];
        ASSERT_GE(x, kBox[f].min);
        ASSERT_LE(x, kBox[f].max);
        auto s = static_cast<int64_t>((x - kBox[f].min) / (kBox[f].max - kBox[f].min) * n);
        ++in_stratum[std::min<int64_t>(s, n - 1)];
      }
      for (int64_t s = 0; s < n; ++s) {
        EXPECT_EQ(in_stratum[s], 1) << "n=" << n << " factor " << f << " stratum " << s;
      }
    }
  }
}

TEST(LatinHypercube, SeedReproducibleAndPinned) {
  EXPECT_EQ(latin_hypercube(kBox, 16, 99), latin_hypercube(kBox, 16, 99));
  EXPECT_NE(latin_hypercube(kBox, 16, 99), latin_hypercube(kBox, 16, 100));
  // Values from the Python transcription of the documented draw order.
  const Points p = latin_hypercube({{600, 5500}, {5, 18}}, 4, 7);
  EXPECT_EQ(p[0][0], 3026.8447131432954);
  EXPECT_EQ(p[0][1], 16.509444695249748);
  EXPECT_EQ(p[2][0], 5344.148074962786);
  EXPECT_EQ(p[3][1], 7.862764975815567);
}

TEST(UniformRandom, CountBoundsSeedAndPinned) {
  const Points p = uniform_random(kBox, 500, 3);
  ASSERT_EQ(p.size(), 500u);
  for (const auto& point : p) {
    for (size_t f = 0; f < kBox.size(); ++f) {
      ASSERT_GE(point[f], kBox[f].min);
      ASSERT_LT(point[f], kBox[f].max);
    }
  }
  EXPECT_EQ(uniform_random(kBox, 32, 3), uniform_random(kBox, 32, 3));
  EXPECT_NE(uniform_random(kBox, 32, 3), uniform_random(kBox, 32, 4));
  const Points q = uniform_random({{600, 5500}, {5, 18}}, 2, 7);
  EXPECT_EQ(q[0][0], 4032.824762680479);
  EXPECT_EQ(q[0][1], 8.623765983159196);
  EXPECT_EQ(q[1][1], 17.754270425194157);
}

TEST(OneAtATime, BaseThenEachFactorAlone) {
  const OneAtATime d = one_at_a_time({1500, 5.2}, {{3000}, {10, 15}});
  ASSERT_EQ(d.points.size(), 4u);
  EXPECT_EQ(d.points[0], (std::vector<double>{1500, 5.2}));
  EXPECT_EQ(d.points[1], (std::vector<double>{3000, 5.2}));
  EXPECT_EQ(d.points[2], (std::vector<double>{1500, 10}));
  EXPECT_EQ(d.points[3], (std::vector<double>{1500, 15}));
  EXPECT_EQ(d.moved, (std::vector<int>{-1, 0, 1, 1}));
  EXPECT_EQ(d.level, (std::vector<int>{-1, 0, 0, 1}));
}

class Csv : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (fs::temp_directory_path() /
             ("vdvp_design_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".csv"))
                .string();
  }
  void TearDown() override { fs::remove(path_); }
  void write(const std::string& text) { std::ofstream(path_) << text; }
  std::string error_of(const std::vector<std::string>& columns) {
    try {
      read_points_csv(path_, columns);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError thrown";
    return "";
  }
  std::string path_;
};

TEST_F(Csv, ReadsColumnsInFactorOrder) {
  write("# comment\np_out_bar, speed_rpm\r\n5.2,1500\n\n10, 3e3\n");
  const CsvPoints c = read_points_csv(path_, {"speed_rpm", "p_out_bar"});
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_EQ(c.points[0], (std::vector<double>{1500, 5.2}));
  EXPECT_EQ(c.points[1], (std::vector<double>{3000, 10}));
  EXPECT_TRUE(c.labels.empty());
}

TEST_F(Csv, ReadsBomCrlfAndQuotedLabels) {
  write("\xEF\xBB\xBFlabel,speed_rpm\r\n\"slow, cold\",600\r\n\r\nfast,5500\r\n");
  const CsvPoints c = read_points_csv(path_, {"speed_rpm"});
  EXPECT_EQ(c.labels, (std::vector<std::string>{"slow, cold", "fast"}));
  EXPECT_EQ(c.points, (Points{{600}, {5500}}));
}

TEST_F(Csv, OptionalLabelColumn) {
  write("label,speed_rpm\nslow,600\nfast,5500\n");
  const CsvPoints c = read_points_csv(path_, {"speed_rpm"});
  EXPECT_EQ(c.labels, (std::vector<std::string>{"slow", "fast"}));
}

TEST_F(Csv, ErrorsNameFileLineAndColumn) {
  write("speed_rpm,p_out_bar\n1500,5\n1500,abc\n");
  std::string msg = error_of({"speed_rpm", "p_out_bar"});
  EXPECT_NE(msg.find(path_ + ":3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("p_out_bar"), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"abc\""), std::string::npos) << msg;

  write("speed_rpm,p_out_bar\n1500\n");
  msg = error_of({"speed_rpm", "p_out_bar"});
  EXPECT_NE(msg.find(path_ + ":2: 1 fields, but the header has 2"), std::string::npos) << msg;

  write("speed_rpm,p_out_bra\n1500,5\n");
  msg = error_of({"speed_rpm", "p_out_bar"});
  EXPECT_NE(msg.find(path_ + ":1: column \"p_out_bra\" is not a factor column"), std::string::npos)
      << msg;

  write("speed_rpm\n1500\n");
  msg = error_of({"speed_rpm", "p_out_bar"});
  EXPECT_NE(msg.find("no column \"p_out_bar\""), std::string::npos) << msg;

  write("speed_rpm\n");
  EXPECT_NE(error_of({"speed_rpm"}).find("no points"), std::string::npos);
  write("");
  EXPECT_NE(error_of({"speed_rpm"}).find("empty"), std::string::npos);
  write("speed_rpm\n1500x\n");
  EXPECT_NE(error_of({"speed_rpm"}).find(":2:"), std::string::npos);
  write("speed_rpm\ninf\n");
  EXPECT_NE(error_of({"speed_rpm"}).find("not a finite number"), std::string::npos);
  fs::remove(path_);
  EXPECT_NE(error_of({"speed_rpm"}).find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace vdvp::studies
