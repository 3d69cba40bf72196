// Host stand-in for the Arduino Servo library: the pulse width on each pin is kept in shim::servo_us.
#pragma once
#include "Arduino.h"

class Servo {
 public:
  uint8_t attach(int pin) {
    pin_ = pin;
    shim::servo_us[pin] = 1500;  // the library's default pulse until the first write
    return 1;
  }
  void detach() {
    if (pin_ >= 0) shim::servo_us[pin_] = -1;
    pin_ = -1;
  }
  bool attached() const { return pin_ >= 0; }
  void writeMicroseconds(int us) {
    if (pin_ >= 0) shim::servo_us[pin_] = us;
  }

 private:
  int pin_ = -1;
};
