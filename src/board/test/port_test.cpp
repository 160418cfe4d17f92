#include <gtest/gtest.h>

#include "test_components.hpp"
#include "vtb/board/scheduler.hpp"

namespace vtb {
namespace {

// A bare component to own ports in these tests.
class Host final : public Component {
 public:
  explicit Host(const std::string& name) : Component(ComponentContext{name, "test.host", 1, nullptr}) {}
  template <Payload T>
  Output<T>& out(const std::string& n, std::size_t = 0) {
    return output<T>(n, "test output");
  }
  template <Payload T>
  Input<T>& in(const std::string& n, InputKind kind, std::size_t depth) {
    return input<T>(n, kind, "test input", depth);
  }
};

TEST(Ports, FanOutSharesOnePayloadWithoutCopies) {
  Host producer("p");
  auto& out = producer.out<Scalar>("out");
  std::vector<std::unique_ptr<Host>> consumers;
  std::vector<Input<Scalar>*> inputs;
  for (int i = 0; i < 8; ++i) {
    std::string name = "c";
    name += std::to_string(i);  // not `"c" + std::to_string(i)`: a false -Wrestrict of GCC 12 at -O3
    consumers.push_back(std::make_unique<Host>(name));
    inputs.push_back(&consumers.back()->in<Scalar>("in", InputKind::kTrigger, 4));
    out.connect(*inputs.back());
  }
  const auto sample = make_sample(5, Frame("laser"), Scalar{3.0});
  out.publish(sample);
  for (auto* in : inputs) {
    auto got = in->take();
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].payload.get(), sample.payload.get()) << "payload was copied";
    EXPECT_EQ(got[0].stamp, 5);
    EXPECT_EQ(got[0].frame.name(), "laser");
  }
  // Every consumer triggered exactly once.
  for (const auto& c : consumers) EXPECT_TRUE(c->triggered());
}

TEST(Ports, KeepLastNCountsDrops) {
  Host producer("p");
  Host consumer("c");
  auto& out = producer.out<Scalar>("out");
  auto& in = consumer.in<Scalar>("in", InputKind::kPassive, 3);
  out.connect(in);
  EXPECT_EQ(out.capacity(), 3u);
  for (int i = 0; i < 10; ++i) out.publish(i, Scalar{double(i)});
  const auto got = in.take();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].value().value, 7.0);
  EXPECT_EQ(got[2].value().value, 9.0);
  EXPECT_EQ(in.dropped(), 7u);
  EXPECT_EQ(in.received(), 3u);
  EXPECT_EQ(out.published(), 10u);
  // Nothing new: no more drops, no more samples.
  EXPECT_TRUE(in.take().empty());
  EXPECT_EQ(in.dropped(), 7u);
}

TEST(Ports, LatestReadsNewestAndCountsOnlyLostSamples) {
  Host producer("p");
  Host consumer("c");
  auto& out = producer.out<Scalar>("out");
  auto& in = consumer.in<Scalar>("in", InputKind::kPassive, 2);
  out.connect(in);
  EXPECT_FALSE(in.latest().has_value());
  for (int i = 0; i < 5; ++i) out.publish(i, Scalar{double(i)});
  EXPECT_EQ(in.latest()->value().value, 4.0);
  EXPECT_EQ(in.dropped(), 3u);  // samples 0..2 left the ring of 2 unread
  EXPECT_FALSE(in.has_new());
}

TEST(Ports, PostOnChangeSuppressesRepeats) {
  Host producer("p");
  Host consumer("c");
  auto& out = producer.out<Scalar>("out");
  auto& in = consumer.in<Scalar>("in", InputKind::kTrigger, 16);
  out.connect(in);
  out.set_post_on_change(true);
  for (double v : {1.0, 1.0, 2.0, 2.0, 2.0, 1.0}) out.publish(0, Scalar{v});
  EXPECT_EQ(out.published(), 3u);
  EXPECT_EQ(out.suppressed(), 3u);
  EXPECT_EQ(in.take().size(), 3u);
}

TEST(Ports, PublishAnyChecksTheType) {
  Host producer("p");
  auto& out = producer.out<Scalar>("out");
  const auto vec = make_sample(0, Frame("x"), Vector3{1, 2, 3});
  EXPECT_THROW(out.publish_any(AnySample::from(vec)), InputError);
  out.publish_any(AnySample::from(make_sample(0, Frame("x"), Scalar{1.0})));
  EXPECT_EQ(out.published(), 1u);
  ASSERT_TRUE(out.latest_any().has_value());
  EXPECT_EQ(out.latest_any()->to_json(), (nlohmann::json{{"value", 1.0}}));
}

TEST(Ports, TapsSeeEveryPublishedSampleTypeErased) {
  Host producer("p");
  auto& out = producer.out<Scalar>("out");
  std::vector<nlohmann::json> seen;
  out.add_tap([&](const OutputBase& o, const AnySample& s) {
    EXPECT_EQ(&o, &out);
    seen.push_back(s.to_json());
  });
  out.publish(1, Scalar{2.5});
  out.publish(2, Scalar{3.5});
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[1]["value"], 3.5);
}

TEST(Payloads, JsonRoundTripAndSchemas) {
  Pose2DWithCovariance pose{{1.0, 2.0, 0.5}, {1, 0, 0, 0, 1, 0, 0, 0, 0.1}};
  const auto& type = payload_type<Pose2DWithCovariance>();
  EXPECT_EQ(type.name, "vtb.Pose2DWithCovariance");
  const auto j = type.encode(&pose);
  const auto back = std::static_pointer_cast<const Pose2DWithCovariance>(type.decode(j));
  EXPECT_EQ(*back, pose);
  EXPECT_EQ(type.schema["type"], "object");
  EXPECT_TRUE(type.schema["properties"].contains("covariance"));
  EXPECT_THROW(type.decode(nlohmann::json{{"x", 1}}), InputError);

  Event e{"mode", "switched", {{"to", "tracking"}}};
  EXPECT_EQ(PayloadTraits<Event>::from_json(PayloadTraits<Event>::to_json(e)), e);
  Pose3DWithCovariance p3;
  p3.position = {1, 2, 3};
  EXPECT_EQ(PayloadTraits<Pose3DWithCovariance>::from_json(PayloadTraits<Pose3DWithCovariance>::to_json(p3)), p3);
  Vector3 v{1, 2, 3};
  EXPECT_EQ(PayloadTraits<Vector3>::from_json(PayloadTraits<Vector3>::to_json(v)), v);
}

}  // namespace
}  // namespace vtb
