#pragma once
// The simulated bench's clock: time advances only when the bench is stepped, so a move takes
// simulated time and nothing sleeps on the wall clock (tests and Monte-Carlo trials run fast and
// reproducibly).
namespace loupe::hw {

class SimClock {
 public:
  double now_s() const { return now_s_; }
  // Advances by dt_s >= 0; throws loupe::Error for a negative or non-finite step.
  void advance(double dt_s);

 private:
  double now_s_ = 0.0;
};

}  // namespace loupe::hw
