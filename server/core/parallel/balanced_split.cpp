#include "core/parallel/balanced_split.h"

#include <algorithm>
#include <cmath>

namespace gouge {

namespace {
// A move of the shares goes half way to the measured ones (a range's time
// is not quite proportional to its length when part of its work is fixed),
// and none happens while no share is off from them by more than this.
constexpr double kShareTolerance = 0.01;
}  // namespace

void BalancedSplit::prepare(int parts) {
    if (static_cast<int>(share_.size()) == parts) return;
    share_.assign(parts, 1.0 / parts);
    time_.assign(parts, {});
    loops_ = 0;
}

void BalancedSplit::range(int part, int n, int& begin, int& end) const {
    const int parts = static_cast<int>(share_.size());
    auto edge = [&](int p) {
        if (p >= parts) return n;
        double cumulative = 0.0;
        for (int q = 0; q < p; ++q) cumulative += share_[q];
        const int raw = std::min(n, static_cast<int>(std::lround(cumulative * n)));
        return raw - raw % 8;
    };
    begin = edge(part);
    end = std::max(begin, edge(part + 1));
}

std::vector<double> equal_time_shares(const std::vector<double>& speed) {
    const int parts = static_cast<int>(speed.size());
    double total = 0.0;
    for (double v : speed) total += v;
    std::vector<double> shares(parts);
    double sum = 0.0;
    for (int p = 0; p < parts; ++p)
        sum += shares[p] = std::clamp(speed[p] / total, 1.0 / (3 * parts), 3.0 / parts);
    for (double& share : shares) share /= sum;
    return shares;
}

// A part's speed is its share over its time.
void BalancedSplit::loop_done() {
    if (++loops_ < kLoopsPerCheck) return;
    loops_ = 0;
    const int parts = static_cast<int>(share_.size());
    std::vector<double> speed(parts);
    bool measured = true;
    for (int p = 0; p < parts; ++p) {
        measured &= time_[p].seconds > 0.0;
        speed[p] = measured ? share_[p] / time_[p].seconds : 0.0;
    }
    time_.assign(parts, {});
    if (!measured) return;  // a part without a measurement: keep the shares
    const std::vector<double> target = equal_time_shares(speed);
    double change = 0.0;
    for (int p = 0; p < parts; ++p) change = std::max(change, std::abs(target[p] - share_[p]));
    if (change <= kShareTolerance) return;
    for (int p = 0; p < parts; ++p) share_[p] += 0.5 * (target[p] - share_[p]);
}

}  // namespace gouge
