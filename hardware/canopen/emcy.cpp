#include "hardware/canopen/emcy.hpp"

namespace ns::canopen {

void EmcyHistory::push(const EmcyRecord& r)
{
    ++total_;
    if (count_ < kCapacity) {
        ring_[(head_ + count_) % kCapacity] = r;
        ++count_;
        return;
    }
    ring_[head_] = r;
    head_ = (head_ + 1) % kCapacity;
}

} // namespace ns::canopen
