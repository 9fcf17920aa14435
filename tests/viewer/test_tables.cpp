#include <gtest/gtest.h>

#include "sim/random.h"
#include "viewer/figures/tables.h"

namespace unscene {
namespace {

std::vector<double> coin_flips(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<double> v(n);
  for (double& x : v) x = rng.uniform() < 0.4 ? 1 : 0;
  return v;
}

TEST(Bootstrap, IntervalContainsTheMeanAndNarrowsWithMoreEpisodes) {
  const Estimate small = bootstrap_mean(coin_flips(50, 1));
  const Estimate large = bootstrap_mean(coin_flips(800, 1));
  for (const Estimate& e : {small, large}) {
    EXPECT_LE(e.lo, e.mean);
    EXPECT_GE(e.hi, e.mean);
    EXPECT_LT(e.lo, e.hi);
  }
  EXPECT_LT(large.hi - large.lo, 0.5 * (small.hi - small.lo));
  // About 1.96 standard errors either side for a proportion near 0.4.
  const double se = std::sqrt(large.mean * (1 - large.mean) / 800);
  EXPECT_NEAR(large.hi - large.lo, 2 * 1.96 * se, 0.3 * 2 * 1.96 * se);
  // Seeded: the same values give the same interval.
  const Estimate again = bootstrap_mean(coin_flips(50, 1));
  EXPECT_EQ(again.lo, small.lo);
  EXPECT_EQ(again.hi, small.hi);
  EXPECT_EQ(bootstrap_mean({}).n, 0);
}

Table sample_table() {
  Table t;
  t.header = {"Model", "SPL"};
  t.rows = {{"Ours: a+b_c", "0.35 [0.30, 0.40]"}, {"Oracle: 100% \"GT\"", "–"}};
  t.rules_after = {0};
  return t;
}

TEST(Tables, LatexIsAnEscapedBooktabsFragment) {
  EXPECT_EQ(sample_table().latex(),
            "% Written by unscene eval; needs \\usepackage{booktabs}.\n"
            "\\begin{tabular}{lc}\n"
            "\\toprule\n"
            "Model & SPL \\\\\n"
            "\\midrule\n"
            "Ours: a+b\\_c & 0.35 [0.30, 0.40] \\\\\n"
            "\\midrule\n"
            "Oracle: 100\\% \"GT\" & -- \\\\\n"
            "\\bottomrule\n"
            "\\end{tabular}\n");
}

TEST(Tables, CsvQuotesWhatNeedsQuoting) {
  EXPECT_EQ(sample_table().csv(),
            "Model,SPL\n"
            "Ours: a+b_c,\"0.35 [0.30, 0.40]\"\n"
            "\"Oracle: 100% \"\"GT\"\"\",–\n");
  EXPECT_EQ(sample_table().markdown(),
            "| Model | SPL |\n|---|---:|\n| Ours: a+b_c | 0.35 [0.30, 0.40] |\n"
            "| Oracle: 100% \"GT\" | – |\n");
}

}  // namespace
}  // namespace unscene
