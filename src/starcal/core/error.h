#pragma once
// Errors thrown by the starcal library. Library code throws; only the CLI exits.
#include <stdexcept>
#include <string>

namespace starcal {

// Base class of every error the library throws. what() is one line, ready for stderr.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad user input: a file (or option) and what is wrong with it.
// what() == "<source>: <problem>", e.g. "frames/a.csv:12: column 'x_px' is not a number".
class InputError : public Error {
 public:
  InputError(const std::string& source, const std::string& problem)
      : Error(source + ": " + problem), source_(source), problem_(problem) {}
  const std::string& source() const { return source_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string source_;
  std::string problem_;
};

// Bad options passed to a library routine (the Ceres-style IsValid() failed).
class OptionsError : public Error {
 public:
  using Error::Error;
};

// A numerical step could not produce a usable result (too few stars, no convergence).
class SolveError : public Error {
 public:
  using Error::Error;
};

// A value outside the domain of a model (non-finite, behind the camera, outside the sensor's
// domain): the model is never extrapolated silently.
class DomainError : public Error {
 public:
  using Error::Error;
};

}  // namespace starcal
