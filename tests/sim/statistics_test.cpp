// Statistics against published references: Student's sleep data (Cushny & Peebles 1905, as in R's
// `sleep` example: t.test gives Welch t = -1.8608, df = 17.776, p = 0.07939 two-sided; pooled
// p = 0.07919; paired t = -4.0621, df = 9, p = 0.002833; 95 % interval of group 1's mean
// [-0.5297804, 2.0297804]), Montgomery's Portland cement mortar example (Design and Analysis of
// Experiments, 2-sample t: sp = 0.284, t0 = -2.20, df = 18), and the thesis's own Tables 5.2-5.4
// (p from t and df). Uneven sample sizes are checked against a hand calculation (numpy-free Python,
// Simpson integration of the t density).

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "coseek/sim/statistics.hpp"

namespace coseek::sim {
namespace {

const std::vector<double> kSleep1{0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0};
const std::vector<double> kSleep2{1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4};

TEST(Statistics, MeanSdAndInterval) {
  EXPECT_NEAR(mean(kSleep1), 0.75, 1e-12);
  EXPECT_NEAR(mean(kSleep2), 2.33, 1e-12);
  EXPECT_NEAR(sample_sd(kSleep1), 1.7890096577591625, 1e-12);
  const SampleSummary s = summarize(kSleep1);
  EXPECT_EQ(s.n, 10u);
  EXPECT_NEAR(s.ci95_low, -0.5297804, 1e-7);
  EXPECT_NEAR(s.ci95_high, 2.0297804, 1e-7);
  EXPECT_NEAR(student_t_quantile(9.0, 0.975), 2.2621571627979176, 1e-9);
  // Degenerate samples are NaN, not a crash.
  EXPECT_TRUE(std::isnan(mean({})));
  EXPECT_TRUE(std::isnan(sample_sd({1.0})));
  EXPECT_TRUE(std::isnan(summarize({3.0}).ci95_low));
}

TEST(Statistics, PooledTTestSleep) {
  const TTestResult r = unpaired_t_test(kSleep1, kSleep2);
  EXPECT_DOUBLE_EQ(r.df, 18.0);
  EXPECT_NEAR(r.t, -1.8608134674868526, 1e-10);
  EXPECT_NEAR(r.p_two_sided, 0.07919, 5e-6);
  EXPECT_NEAR(r.p_one_sided, 0.03959335710796247, 1e-8);
  EXPECT_NEAR(r.mean_difference, -1.58, 1e-12);
}

TEST(Statistics, WelchTTestSleep) {
  const TTestResult r = welch_t_test(kSleep1, kSleep2);
  EXPECT_NEAR(r.df, 17.776, 5e-4);
  EXPECT_NEAR(r.t, -1.8608, 5e-5);
  EXPECT_NEAR(r.p_two_sided, 0.07939, 5e-6);
}

TEST(Statistics, PairedTTestSleep) {
  const TTestResult r = paired_t_test(kSleep1, kSleep2);
  EXPECT_DOUBLE_EQ(r.df, 9.0);
  EXPECT_NEAR(r.t, -4.0621, 5e-5);
  EXPECT_NEAR(r.p_two_sided, 0.002833, 5e-7);
  EXPECT_NEAR(r.p_one_sided, 0.0014164450986942634, 1e-9);
  // Swapping the samples flips t, not p.
  const TTestResult s = paired_t_test(kSleep2, kSleep1);
  EXPECT_NEAR(s.t, -r.t, 1e-12);
  EXPECT_NEAR(s.p_one_sided, r.p_one_sided, 1e-15);
}

TEST(Statistics, MontgomeryCementMortar) {
  const std::vector<double> modified{16.85, 16.40, 17.21, 16.35, 16.52,
                                     17.04, 16.96, 17.15, 16.59, 16.57};
  const std::vector<double> unmodified{16.62, 16.75, 17.37, 17.12, 16.98,
                                       16.87, 17.34, 17.02, 17.08, 17.27};
  EXPECT_NEAR(mean(modified), 16.76, 5e-3);
  EXPECT_NEAR(mean(unmodified), 17.04, 5e-3);
  const TTestResult r = unpaired_t_test(modified, unmodified);
  EXPECT_DOUBLE_EQ(r.df, 18.0);
  EXPECT_NEAR(r.t, -2.20, 0.02);  // the book rounds to two decimals
  EXPECT_NEAR(r.t, -2.1868757949582633, 1e-9);
  EXPECT_NEAR(r.p_one_sided, 0.02109835796244769, 1e-8);
}

TEST(Statistics, UnevenSampleSizes) {
  const std::vector<double> a{12.1, 9.8, 11.4, 10.9, 13.0, 10.2, 11.7};
  const std::vector<double> b{9.9, 10.4, 8.7, 10.1, 9.2};
  const TTestResult pooled = unpaired_t_test(a, b);
  EXPECT_DOUBLE_EQ(pooled.df, 10.0);
  EXPECT_NEAR(pooled.t, 2.9118529234422246, 1e-10);
  EXPECT_NEAR(pooled.p_one_sided, 0.0077577079442971986, 1e-8);
  const TTestResult welch = welch_t_test(a, b);
  EXPECT_NEAR(welch.df, 9.922157787916701, 1e-9);
  EXPECT_NEAR(welch.t, 3.151017367848661, 1e-10);
  EXPECT_NEAR(welch.p_one_sided, 0.005205820593496557, 1e-8);
}

// The thesis's Tables 5.2-5.4: one-sided p of |t| with df = 40 (21 + 21 - 2), and the marks.
TEST(Statistics, ThesisTablesPFromT) {
  struct Row {
    double t, p;
    const char* mark;
  };
  const Row rows[] = {
      {0.76303, 0.224963, "ns"}, {0.96416, 0.170379, "ns"}, {0.27752, 0.391405, "ns"},
      {3.15305, 0.00153, "**"},  {4.69843, 0.000015, "**"}, {3.08462, 0.001844, "**"},
      {1.3801, 0.087611, "*"},   {3.10184, 0.00176, "**"},  {2.49159, 0.008482, "**"}};
  for (const Row& row : rows) {
    const double p = student_t_upper_tail(40.0, row.t);
    // The thesis prints 6 decimals (or 2 significant digits for small p).
    EXPECT_NEAR(p, row.p, std::max(2e-6, 0.01 * row.p)) << "t = " << row.t;
    EXPECT_EQ(significance_mark(p), row.mark) << "t = " << row.t;
  }
  EXPECT_EQ(significance_mark(0.049), "**");
  EXPECT_EQ(significance_mark(0.05), "*");
  EXPECT_EQ(significance_mark(0.10), "ns");
}

TEST(Statistics, NoSpread) {
  const TTestResult same = unpaired_t_test({2.0, 2.0, 2.0}, {2.0, 2.0});
  EXPECT_EQ(same.t, 0.0);
  EXPECT_EQ(same.p_two_sided, 1.0);
  const TTestResult differ = paired_t_test({3.0, 4.0, 5.0}, {2.0, 3.0, 4.0});
  EXPECT_TRUE(std::isinf(differ.t));
  EXPECT_GT(differ.t, 0.0);
  EXPECT_EQ(differ.p_one_sided, 0.0);
  EXPECT_THROW((void)paired_t_test({1.0, 2.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW((void)unpaired_t_test({1.0}, {2.0}), std::invalid_argument);
}

}  // namespace
}  // namespace coseek::sim
