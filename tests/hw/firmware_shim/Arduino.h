// Host stand-in for the few Arduino APIs the reference sketches use (hw_bridge/firmware/), so that
// each sketch can be compiled with g++ and its serial behaviour compared with the Python emulator
// (tests/hw/test_hw_firmware*.py). State the test script sets or prints lives in namespace shim.
#pragma once
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <string>

#define OUTPUT 1
#define INPUT 0
#define HIGH 1
#define LOW 0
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
extern int dout[32];          // last digitalWrite value per pin
extern int adc;               // value analogRead returns for a pin without its own value
extern int adc_pin[32];       // per-pin analogRead value, -1: use adc
extern int servo_us[32];      // pulse width a Servo drives on a pin (us), -1: detached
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
inline void digitalWrite(int pin, int value) { shim::dout[pin] = value ? HIGH : LOW; }
inline int analogRead(int pin) { return shim::adc_pin[pin] >= 0 ? shim::adc_pin[pin] : shim::adc; }
inline void analogReadResolution(int) {}
