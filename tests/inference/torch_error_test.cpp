// LibTorch exceptions become mvpd error codes in one classifier (torch_error.hpp): out of memory
// is kResourceExhausted whatever LibTorch throws for it, so the daemon and mvpctl decide by code.
#include <ATen/ATen.h>
#include <c10/util/Exception.h>
#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <fstream>
#include <new>
#include <string>
#include <vector>

#include "fixture.hpp"
#include "mvpd/base/exit_code.hpp"
#include "mvpd/inference/core/torch_error.hpp"
#include "mvpd/inference/image.hpp"
#include "mvpd/inference/model/official_config.hpp"
#include "mvpd/inference/pipeline.hpp"

namespace mvpd::inference {
namespace {

template <typename Throw>
Error classified(Throw&& thrower, TorchOrigin origin = TorchOrigin::kComputation) {
  try {
    thrower();
  } catch (const std::exception& e) {
    return classify_torch_exception(e, "ctx", origin);
  }
  ADD_FAILURE() << "nothing was thrown";
  return {};
}

// Catches a device out-of-memory (c10::OutOfMemoryError, as the CUDA allocator throws it) or a
// std::bad_alloc being reported as kInternal, which made the daemon match message text.
TEST(TorchError, OutOfMemoryTypesAreResourceExhausted) {
  auto oom =
      classified([] { TORCH_CHECK_WITH(OutOfMemoryError, false, "Tried to allocate 2 GiB"); });
  EXPECT_EQ(oom.code, ErrorCode::kResourceExhausted) << oom.message;
  EXPECT_EQ(oom.message, "ctx: Tried to allocate 2 GiB");
  auto bad = classified([] { throw std::bad_alloc(); }, TorchOrigin::kInputData);
  EXPECT_EQ(bad.code, ErrorCode::kResourceExhausted) << bad.message;
  EXPECT_EQ(exit_status(bad), kExitFailure);
}

// Catches input errors (a bad checkpoint's shapes, an index out of range) and our own bugs being
// lumped together: the origin decides kInvalidInput (exit 2) against kInternal (exit 1).
TEST(TorchError, OtherFailuresFollowTheirOrigin) {
  auto index = [] { TORCH_CHECK_INDEX(false, "index 7 is out of bounds"); };
  EXPECT_EQ(classified(index, TorchOrigin::kInputData).code, ErrorCode::kInvalidInput);
  EXPECT_EQ(classified(index, TorchOrigin::kComputation).code, ErrorCode::kInternal);
  auto shape = [] { TORCH_CHECK(false, "size mismatch [3] vs [4]"); };
  EXPECT_EQ(classified(shape, TorchOrigin::kInputData).code, ErrorCode::kInvalidInput);
  EXPECT_EQ(classified(shape, TorchOrigin::kFileIo).code, ErrorCode::kIo);
  const Error e = classified(shape);
  EXPECT_EQ(e.code, ErrorCode::kInternal);
  // No C++ backtrace in the one sentence the user sees.
  EXPECT_EQ(e.message.find("Exception raised from"), std::string::npos) << e.message;
}

// Lowers the soft address-space limit to what the process maps now plus `headroom` for as long as
// it lives, so the next large allocation fails the way it does on a full machine.
class AddressSpaceLimit {
 public:
  explicit AddressSpaceLimit(std::size_t headroom) {
    ::getrlimit(RLIMIT_AS, &saved_);
    std::ifstream statm("/proc/self/statm");
    std::size_t pages = 0;
    statm >> pages;
    rlimit lowered = saved_;
    lowered.rlim_cur = pages * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE)) + headroom;
    ok_ = pages > 0 && ::setrlimit(RLIMIT_AS, &lowered) == 0;
  }
  ~AddressSpaceLimit() { ::setrlimit(RLIMIT_AS, &saved_); }
  AddressSpaceLimit(const AddressSpaceLimit&) = delete;
  AddressSpaceLimit& operator=(const AddressSpaceLimit&) = delete;
  bool ok() const { return ok_; }

 private:
  rlimit saved_{};
  bool ok_ = false;
};

// A real allocation failure: LibTorch's CPU allocator reports it as a plain c10::Error (1.13) and
// the classifier must still say kResourceExhausted (catches the CPU case being missed because
// only the CUDA exception type is checked).
TEST(ResourceExhausted, CpuAllocatorFailureIsRecognised) {
  Status st;
  {
    AddressSpaceLimit limit(16u << 20);
    ASSERT_TRUE(limit.ok());
    st = torch_guard("allocating", []() -> Status {
      auto t = at::empty({int64_t{1} << 30}, at::kFloat);  // 4 GiB
      return {};
    });
  }
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kResourceExhausted) << st.error().message;
}

// The forced allocation failure through the product path: Pipeline::run on the fixture model
// when its activations cannot be allocated must return kResourceExhausted (exit 1), not kInternal,
// and the Pipeline must work again once memory is back (the daemon keeps running after an OOM).
// Runs in its own process (ctest inference.ResourceExhausted) with one intra-op thread, so no
// thread pool or allocator cache from earlier work can hide the limit.
TEST(ResourceExhausted, PipelineRunUnderMemoryLimitReportsCode) {
  MVPD_REQUIRE_FIXTURE();
  auto cfg = load_official_config(test::fixture("model_config.yaml"));
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  std::vector<ViewCamera> cameras;
  for (const auto& v : test::views_from_inputs(test::read_fixture("inputs.pt")))
    cameras.push_back(v.camera);
  std::vector<cv::Mat> frames;
  for (std::size_t v = 0; v < cameras.size(); ++v) {
    auto img = load_image(test::fixture("images/view_" + std::to_string(v) + ".png"));
    ASSERT_TRUE(img.ok()) << img.error().message;
    frames.push_back(img.value());
  }
  PipelineOptions options;
  options.threads = 1;
  auto pipeline = Pipeline::create(cfg.value(), test::fixture("model.pth.tar"), cameras, options);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;

  Result<FrameResult> starved = make_error(ErrorCode::kInternal, "not run");
  {
    // The first backbone activation is 3 x 64 x 96 x 160 floats (11.8 MB), more than the 8 MiB
    // headroom. malloc_trim hands back what loading the 79 MB checkpoint freed, so the run
    // cannot live on memory the allocator kept (checked also with the GLIBC_TUNABLES of
    // docs/performance.md, which keep freed memory).
    ::malloc_trim(0);
    AddressSpaceLimit limit(8u << 20);
    ASSERT_TRUE(limit.ok());
    starved = pipeline.value()->run(frames, 0.0);
  }
  ASSERT_FALSE(starved.ok()) << "the run fitted in 8 MiB of address space: the test proves nothing";
  EXPECT_EQ(starved.error().code, ErrorCode::kResourceExhausted) << starved.error().message;
  EXPECT_EQ(exit_status(starved.error()), kExitFailure);

  auto again = pipeline.value()->run(frames, 0.0);
  EXPECT_TRUE(again.ok()) << again.error().message;
}

}  // namespace
}  // namespace mvpd::inference
