#pragma once
// error.timing.<payload>: latency, timestamp jitter and random sample drops for any payload type
// (one registered type per payload: error.timing.laser_scan, error.timing.odometry, ...).
//
// Latency delays both the delivery and (stamp_mode "delayed", the default) the stamp: a sample
// stamped t is published when sim time reaches t + latency_s, stamped t + latency_s + jitter
// (a receiver that stamps on arrival). With stamp_mode "measurement" the stamp stays t (+ jitter)
// and only the delivery is late (a sensor that stamps at measurement time).
//
// How a triggered component publishes later: the model is also periodic, at rate_hz (default
// 1 kHz). Every run, triggered or periodic, first queues the fresh input samples, then publishes
// every queued sample whose delivery time has come, in arrival order. So delivery happens at the
// first instant >= t + latency_s on the periodic grid (or at once in the arrival instant when
// the latency is 0 or already over): the delivery resolution is 1/rate_hz. This was chosen over
// "publish at the next input" because it does not depend on the input rate and works for a
// single sample. Samples still queued when the run ends are not delivered (report: "pending").
//
// Jitter is Gaussian (σ = jitter_s) on the stamp only; it does not reorder the delivery, but it
// can make consecutive stamps non-monotonic when jitter_s is not small against the sample period.
// A sample is dropped (never published) with probability drop_probability.

#include <deque>

#include "vtb/board/component.hpp"

namespace vtb::errors {

template <Payload T>
class Timing final : public Component {
 public:
  explicit Timing(const ComponentContext& ctx) : Component(ctx) {
    periodic(1000.0);
    bypass(in_, out_);
  }

  void start(TimeNs) override {
    queue_.clear();
    rng_drop_ = rng().fork("drops");
    rng_jitter_ = rng().fork("jitter");
    delivered_ = dropped_ = 0;
  }
  void tick(TimeNs now) override { service(now); }
  void react(TimeNs now) override { service(now); }
  [[nodiscard]] nlohmann::json report() const override {
    return {{"delivered", delivered_}, {"dropped", dropped_}, {"pending", queue_.size()}};
  }

  /// Queues the fresh input and publishes what is due at `now` (public for tests).
  void service(TimeNs now) {
    const TimeNs latency = seconds_to_ns(latency_.value());
    in_.consume([&](const Sample<T>& s) {
      // Always draw both numbers so that one parameter does not shift the other's stream.
      const bool drop = rng_drop_.uniform() < drop_probability_.value();
      const double jitter = rng_jitter_.normal() * jitter_.value();
      if (drop) {
        ++dropped_;
        return;
      }
      Sample<T> late = s;  // shares the payload: timing errors do not touch the data
      late.stamp = s.stamp + (stamp_mode_.value() == "delayed" ? latency : 0) + seconds_to_ns(jitter);
      queue_.push_back(Pending{s.stamp + latency, std::move(late)});
    });
    while (!queue_.empty() && queue_.front().deliver_at <= now) {
      out_.publish(std::move(queue_.front().sample));
      queue_.pop_front();
      ++delivered_;
    }
  }

 private:
  struct Pending {
    TimeNs deliver_at;
    Sample<T> sample;
  };
  Input<T>& in_ = input<T>("in", InputKind::kTrigger, "samples on time", 64);
  Output<T>& out_ = output<T>("out", "the same payloads, late, with jittered stamps, some dropped");
  Param<double>& latency_ = param<double>("latency_s", 0.0).unit("s").range(0.0, 3600.0)
                                .doc("delay from a sample's stamp to its delivery");
  Param<double>& jitter_ = param<double>("jitter_s", 0.0).unit("s").range(0.0, 10.0)
                               .doc("standard deviation of the Gaussian error added to the stamps");
  Param<double>& drop_probability_ = param<double>("drop_probability", 0.0).range(0.0, 1.0)
                                         .doc("probability that a sample is lost");
  Param<std::string>& stamp_mode_ = param("stamp_mode", "delayed").one_of({"delayed", "measurement"})
                                        .doc("delayed: stamp += latency_s (stamped on arrival); measurement: stamp kept");
  std::deque<Pending> queue_;
  RandomStream rng_drop_;
  RandomStream rng_jitter_;
  std::uint64_t delivered_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace vtb::errors
