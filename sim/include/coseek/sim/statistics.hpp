#pragma once
// Sample statistics and t-tests for experiments (thesis 5.4, Tables 5.1-5.4): mean, sample
// standard deviation, the Student-t confidence interval of the mean, the unpaired t-test with
// pooled variance (the thesis's tests: df = n1 + n2 - 2), Welch's unequal-variance variant and the
// paired t-test (df = n - 1).
//
// Sign and tail convention: t is computed for mean(a) - mean(b) (paired: mean of a[i] - b[i]);
// p_one_sided is P(T >= |t|), the one-tailed p of the observed direction. This is what the thesis
// reports (Table 5.2 lists t = 0.27752, p = 0.391405 for Bidirectional, whose mean time is *above*
// None's: the sign was dropped and the tail taken in the observed direction, as spreadsheet
// TTEST(tails = 1) does). p_two_sided is 2 * P(T >= |t|).

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace coseek::sim {

// Arithmetic mean; NaN for an empty sample.
[[nodiscard]] double mean(const std::vector<double>& x);
// Sample standard deviation (divisor n - 1); NaN for fewer than two values.
[[nodiscard]] double sample_sd(const std::vector<double>& x);
// Two-sided Student-t confidence interval of the mean at `level` (0.95: the 95 % interval);
// {NaN, NaN} for fewer than two values.
[[nodiscard]] std::pair<double, double> mean_confidence_interval(const std::vector<double>& x,
                                                                 double level = 0.95);
// Quantile of Student's t distribution with `df` degrees of freedom (df > 0, 0 < probability < 1).
[[nodiscard]] double student_t_quantile(double df, double probability);
// P(T >= t) for Student's t distribution with `df` degrees of freedom.
[[nodiscard]] double student_t_upper_tail(double df, double t);

struct SampleSummary {
  std::size_t n = 0;
  double mean = 0.0;
  double sd = 0.0;
  double ci95_low = 0.0;
  double ci95_high = 0.0;
};
[[nodiscard]] SampleSummary summarize(const std::vector<double>& x);

struct TTestResult {
  double df = 0.0;
  double t = 0.0;
  double p_one_sided = 1.0;  // P(T >= |t|): the thesis's one-sided p
  double p_two_sided = 1.0;
  double mean_difference = 0.0;  // mean(a) - mean(b), or the mean of the paired differences
};

// Unpaired two-sample t-test with pooled variance (thesis Tables 5.2-5.4). Needs n1 + n2 > 2.
// Two samples without any spread: t = 0 and p = 1 when the means agree, t = +-inf and p = 0
// otherwise.
[[nodiscard]] TTestResult unpaired_t_test(const std::vector<double>& a,
                                          const std::vector<double>& b);
// Welch's unequal-variance t-test (Welch-Satterthwaite degrees of freedom). Needs n1, n2 >= 2.
[[nodiscard]] TTestResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b);
// Paired t-test on a[i] - b[i] (same length, at least two pairs), df = n - 1.
[[nodiscard]] TTestResult paired_t_test(const std::vector<double>& a, const std::vector<double>& b);

// The thesis's significance marks (Tables 5.2-5.4). The tables mark p = 0.087611 with "*", every
// p below 0.01 with "**", and the text calls p = 0.0876 "insignificant at p = .05"; no p between
// 0.01 and 0.05 occurs, so "**" could mean p < 0.05 or p < 0.01. coseek decides: "**" p < 0.05
// (the significance level the text names), "*" p < 0.10, "ns" otherwise.
inline constexpr double kSignificantP = 0.05;
inline constexpr double kMarginalP = 0.10;
[[nodiscard]] std::string significance_mark(double p_one_sided);

}  // namespace coseek::sim
