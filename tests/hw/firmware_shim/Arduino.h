// Host stand-in for the few Arduino APIs regulator_bridge.ino uses, so that the sketch can be
// compiled with g++ and its serial behaviour compared with the Python emulator (test_hw_firmware.py).
#pragma once
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <string>

#define OUTPUT 1
#define A0 14
#define A1 15
#define A2 16
#define A3 17
#define A4 18
#define A5 19

namespace shim {
extern std::string rx;        // bytes the host sent, not yet read by the sketch
extern std::string tx;        // bytes the sketch wrote
extern unsigned long now_ms;  // value of millis()
extern int pwm[32];           // last analogWrite value per pin
extern int adc;               // value every analogRead returns
}  // namespace shim

struct ShimSerial {
  void begin(unsigned long) {}
  int available() { return (int)shim::rx.size(); }
  int read() {
    if (shim::rx.empty()) return -1;
    int c = (unsigned char)shim::rx[0];
    shim::rx.erase(0, 1);
    return c;
  }
  void print(const char *s) { shim::tx += s; }
  void print(char c) { shim::tx += c; }
};
extern ShimSerial Serial;

inline unsigned long millis() { return shim::now_ms; }
inline void pinMode(int, int) {}
inline void analogWrite(int pin, int value) { shim::pwm[pin] = value; }
inline int analogRead(int) { return shim::adc; }
