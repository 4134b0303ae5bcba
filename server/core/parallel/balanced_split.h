#pragma once
// One contiguous range of [0, n) per thread, sized so that the threads take
// about as long: for an elementwise loop whose threads do not run at the same
// speed (the cores of a virtual machine can differ by a quarter) or whose
// ranges carry unequal extra work (the step's first loop also finishes the
// put-off contact sums, all in the last thread's range). Each part's time is
// measured; every kLoopsPerCheck loops the shares move to the measured
// speeds. Where the ranges end changes no result: the loops it serves compute
// every element as one thread would.
#include <vector>

namespace gouge {

// The shares of the work with which parts of these speeds (work per second)
// would take equally long: in proportion to the speeds, each kept within a
// factor 3 of equal, summing to 1. Used by BalancedSplit and by the contact
// pass's blocks (contacts.cpp).
std::vector<double> equal_time_shares(const std::vector<double>& speed);

class BalancedSplit {
public:
    // Before each loop, by the caller: `parts` ranges (a new count starts equal).
    void prepare(int parts);
    // Thread `part`'s range [begin, end) of [0, n), ends multiples of 8 (except n).
    void range(int part, int n, int& begin, int& end) const;
    // The time part `part` took in this loop [s], by that part's thread.
    void record(int part, double seconds) { time_[part].seconds += seconds; }
    // After each loop, by the caller: counts it and moves the shares when due.
    void loop_done();

    static constexpr int kLoopsPerCheck = 32;

private:
    std::vector<double> share_;  // of the n elements, per part; sums to 1
    struct alignas(64) Time {    // each part's own cache line
        double seconds = 0.0;
    };
    std::vector<Time> time_;
    int loops_ = 0;
};

}  // namespace gouge
