#pragma once
// The progress callback of the pipeline's long steps.
#include <functional>

namespace starcal::pipeline {

// Progress callback: (items done, items total).
using Progress = std::function<void(int, int)>;

}  // namespace starcal::pipeline
