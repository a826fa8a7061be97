// Shared helpers for the inference tests: locating and reading the r18-3view reference fixture.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <vector>

#include "mvpd/inference/core/checkpoint.hpp"
#include "mvpd/inference/model/model_config.hpp"
#include "mvpd/inference/model/view_geometry.hpp"

namespace mvpd::inference::test {

// ${MVPD_SHARED_DIR}/fixtures/mvp/r18-3view, or "" when the fixture is absent.
std::string fixture_dir();
std::string fixture(const std::string& name);  // fixture_dir() + "/" + name

// Reads a .pt fixture with the product's reader; fails the current test when unreadable.
TensorDict read_fixture(const std::string& name);
at::Tensor get(const TensorDict& dict, const std::string& key);

// The per-view cameras and crops exactly as stored in inputs.pt (the official meta).
std::vector<ViewInput> views_from_inputs(const TensorDict& inputs);

double max_abs_diff(const at::Tensor& a, const at::Tensor& b);

}  // namespace mvpd::inference::test

#define MVPD_REQUIRE_FIXTURE()                                                           \
  do {                                                                                   \
    if (::mvpd::inference::test::fixture_dir().empty())                                 \
      GTEST_SKIP() << "reference fixture fixtures/mvp/r18-3view not found under "        \
                   << MVPD_SHARED_DIR;                                                   \
  } while (0)
