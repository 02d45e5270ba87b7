// Cancelling a long computation from outside, as OpenVDB's tools take an interrupter
// (openvdb::util::NullInterrupter): the computation calls wasInterrupted() at safe points
// (bakeHarmonic: after the voxelisation, after the system, after every block of cage vertices)
// and, when it returns true, stops by throwing Cancelled. Nothing is written then.
#pragma once

#include <stdexcept>
#include <string>

namespace cagebake {

class Interrupter {
 public:
  virtual ~Interrupter() = default;
  // percent: how far the computation is (0..100), or -1 when it cannot say. Called from the
  // thread that runs the computation, never concurrently.
  virtual bool wasInterrupted(int percent = -1) = 0;
};

// Thrown by a computation whose interrupter asked it to stop.
class Cancelled : public std::runtime_error {
 public:
  explicit Cancelled(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace cagebake
