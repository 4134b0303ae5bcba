#include "service/query_board.h"

#include <algorithm>

#include "service/protocol.h"

namespace gouge::service {

v1::Reply QueryView::reply_to(std::uint64_t request_id, const v1::QueryRequest& query) const {
    v1::Reply reply = ok_reply(request_id);
    reply.set_step(step);
    reply.set_time(time);
    v1::QueryReply* q = reply.mutable_query();
    *q = plain;
    if (query.profile_bins() > 0)
        if (auto it = profiles.find(query.profile_bins()); it != profiles.end())
            *q->mutable_profiles() = it->second;
    if (query.pressure() && pressure) *q->mutable_pressure() = *pressure;
    return reply;
}

QueryAnswers::QueryAnswers(const QueryView& view)
    : view_(view), plain_body_(view.reply_to(0, v1::QueryRequest()).SerializeAsString()) {}

std::string QueryAnswers::bytes(std::uint64_t request_id, const v1::QueryRequest& query) const {
    if (query.profile_bins() > 0 || query.pressure())
        return view_.reply_to(request_id, query).SerializeAsString();
    v1::Reply header;
    header.set_request_id(request_id);
    return header.SerializeAsString() + plain_body_;
}

std::uint64_t QueryBoard::ask(const v1::QueryRequest& query) {
    std::lock_guard<std::mutex> lock(mutex_);
    wants_.through = ++last_number_;
    if (query.profile_bins() > 0) wants_.profile_bins.insert(query.profile_bins());
    wants_.pressure = wants_.pressure || query.pressure();
    asked_.store(true, std::memory_order_relaxed);
    return last_number_;
}

QueryWants QueryBoard::take() {
    std::lock_guard<std::mutex> lock(mutex_);
    QueryWants taken = std::move(wants_);
    wants_ = {};
    asked_.store(false, std::memory_order_relaxed);
    return taken;
}

void QueryBoard::publish(std::shared_ptr<const QueryView> view) {
    std::lock_guard<std::mutex> lock(mutex_);
    latest_ = std::move(view);
}

std::shared_ptr<const QueryView> QueryBoard::latest() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return latest_;
}

void QueryPacing::built(Clock::time_point start, Clock::time_point end, std::uint64_t queries) {
    const auto cost = std::chrono::duration_cast<std::chrono::microseconds>(end - start);
    next_ = end + std::max<std::chrono::microseconds>(kCostFactor * cost,
                                                      static_cast<long>(queries) * kReplySpacing);
}

}  // namespace gouge::service
