// Several ScanObservers behind the pipeline's one observer seam (the live feed of the map
// server, the Post-Filter stage). Called on the SLAM thread: each observer must not block.
#pragma once

#include <array>
#include <cstddef>

#include "pipeline/pipeline2d.hpp"

namespace refmap::pipeline {

class ObserverFanout : public ScanObserver {
 public:
  static constexpr std::size_t kMax = 4;

  // Ignores null observers and more than kMax.
  void add(ScanObserver* observer) {
    if (observer && count_ < kMax) observers_[count_++] = observer;
  }
  void on_scan(const MaskedScan& scan, const slam::ScanResult& result) override {
    for (std::size_t i = 0; i < count_; ++i) observers_[i]->on_scan(scan, result);
  }

 private:
  std::array<ScanObserver*, kMax> observers_{};
  std::size_t count_ = 0;
};

}  // namespace refmap::pipeline
