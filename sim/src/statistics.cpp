#include "coseek/sim/statistics.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <boost/math/distributions/students_t.hpp>

namespace coseek::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Sum of squared deviations from the mean.
double sum_squares(const std::vector<double>& x, double m) {
  double s = 0.0;
  for (double v : x) s += (v - m) * (v - m);
  return s;
}

// t and p from a mean difference, its standard error and df.
TTestResult finish_test(double difference, double standard_error, double df) {
  TTestResult r;
  r.df = df;
  r.mean_difference = difference;
  if (!(standard_error > 0.0)) {
    // No spread in either sample: the difference is certain.
    if (difference == 0.0) {
      r.t = 0.0;
      r.p_one_sided = 0.5;
      r.p_two_sided = 1.0;
    } else {
      r.t = difference > 0.0 ? std::numeric_limits<double>::infinity()
                             : -std::numeric_limits<double>::infinity();
      r.p_one_sided = 0.0;
      r.p_two_sided = 0.0;
    }
    return r;
  }
  r.t = difference / standard_error;
  r.p_one_sided = student_t_upper_tail(df, std::abs(r.t));
  r.p_two_sided = std::min(1.0, 2.0 * r.p_one_sided);
  return r;
}

}  // namespace

double mean(const std::vector<double>& x) {
  if (x.empty()) return kNaN;
  double s = 0.0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double sample_sd(const std::vector<double>& x) {
  if (x.size() < 2) return kNaN;
  return std::sqrt(sum_squares(x, mean(x)) / static_cast<double>(x.size() - 1));
}

double student_t_quantile(double df, double probability) {
  if (!(df > 0.0) || !(probability > 0.0 && probability < 1.0)) {
    throw std::invalid_argument("student_t_quantile: needs df > 0 and 0 < p < 1");
  }
  return boost::math::quantile(boost::math::students_t_distribution<double>(df), probability);
}

double student_t_upper_tail(double df, double t) {
  if (!(df > 0.0)) throw std::invalid_argument("student_t_upper_tail: needs df > 0");
  if (std::isinf(t)) return t > 0.0 ? 0.0 : 1.0;
  return boost::math::cdf(
      boost::math::complement(boost::math::students_t_distribution<double>(df), t));
}

std::pair<double, double> mean_confidence_interval(const std::vector<double>& x, double level) {
  if (x.size() < 2) return {kNaN, kNaN};
  const double m = mean(x);
  const double half = student_t_quantile(static_cast<double>(x.size() - 1), 0.5 + 0.5 * level) *
                      sample_sd(x) / std::sqrt(static_cast<double>(x.size()));
  return {m - half, m + half};
}

SampleSummary summarize(const std::vector<double>& x) {
  SampleSummary s;
  s.n = x.size();
  s.mean = mean(x);
  s.sd = sample_sd(x);
  const auto [lo, hi] = mean_confidence_interval(x, 0.95);
  s.ci95_low = lo;
  s.ci95_high = hi;
  return s;
}

TTestResult unpaired_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty() || a.size() + b.size() < 3) {
    throw std::invalid_argument("unpaired_t_test: needs n1, n2 >= 1 and n1 + n2 > 2");
  }
  const double n1 = static_cast<double>(a.size());
  const double n2 = static_cast<double>(b.size());
  const double ma = mean(a);
  const double mb = mean(b);
  const double df = n1 + n2 - 2.0;
  const double pooled_var = (sum_squares(a, ma) + sum_squares(b, mb)) / df;
  return finish_test(ma - mb, std::sqrt(pooled_var * (1.0 / n1 + 1.0 / n2)), df);
}

TTestResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() < 2 || b.size() < 2) {
    throw std::invalid_argument("welch_t_test: needs at least two values per sample");
  }
  const double n1 = static_cast<double>(a.size());
  const double n2 = static_cast<double>(b.size());
  const double ma = mean(a);
  const double mb = mean(b);
  const double v1 = sum_squares(a, ma) / (n1 - 1.0) / n1;  // squared standard error of mean(a)
  const double v2 = sum_squares(b, mb) / (n2 - 1.0) / n2;
  const double se2 = v1 + v2;
  // Welch-Satterthwaite; with no spread at all it is undefined: fall back to the pooled df.
  const double df =
      se2 > 0.0 ? se2 * se2 / (v1 * v1 / (n1 - 1.0) + v2 * v2 / (n2 - 1.0)) : n1 + n2 - 2.0;
  return finish_test(ma - mb, std::sqrt(se2), df);
}

TTestResult paired_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.size() < 2) {
    throw std::invalid_argument("paired_t_test: needs two samples of the same length >= 2");
  }
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  const double n = static_cast<double>(d.size());
  return finish_test(mean(d), sample_sd(d) / std::sqrt(n), n - 1.0);
}

std::string significance_mark(double p_one_sided) {
  if (p_one_sided < kSignificantP) return "**";
  if (p_one_sided < kMarginalP) return "*";
  return "ns";
}

}  // namespace coseek::sim
