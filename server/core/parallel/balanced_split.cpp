#include "core/parallel/balanced_split.h"

#include <algorithm>
#include <cmath>

namespace gouge {

namespace {
// A move of the shares goes half way to the measured ones (a range's time
// is not quite proportional to its length when part of its work is fixed),
// and none happens below this change of any share.
constexpr double kShareTolerance = 0.005;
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

// A part's speed is its share over its time; the shares that would make the
// times equal are in proportion to the speeds, each kept within a factor 3
// of equal.
void BalancedSplit::loop_done() {
    if (++loops_ < kLoopsPerCheck) return;
    loops_ = 0;
    const int parts = static_cast<int>(share_.size());
    std::vector<double> target(parts);
    double total = 0.0;
    for (int p = 0; p < parts; ++p) {
        if (!(time_[p].seconds > 0.0)) {  // a part without a measurement: keep the shares
            time_.assign(parts, {});
            return;
        }
        total += target[p] = share_[p] / time_[p].seconds;
    }
    double sum = 0.0, change = 0.0;
    for (int p = 0; p < parts; ++p) {
        target[p] = std::clamp(target[p] / total, 1.0 / (3 * parts), 3.0 / parts);
        sum += target[p];
    }
    for (int p = 0; p < parts; ++p) {
        target[p] = share_[p] + 0.5 * (target[p] / sum - share_[p]);
        change = std::max(change, std::abs(target[p] - share_[p]));
    }
    if (change > kShareTolerance) {
        double norm = 0.0;
        for (double t : target) norm += t;
        for (int p = 0; p < parts; ++p) share_[p] = target[p] / norm;
    }
    time_.assign(parts, {});
}

}  // namespace gouge
