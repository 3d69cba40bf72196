// Host stand-in for the Arduino Wire (I2C) library: devices are 16-bit register files in shim::i2c_reg.
#pragma once
#include "Arduino.h"

namespace shim {
extern bool i2c_present[128];     // a device answers at this 7-bit address
extern uint16_t i2c_reg[128][8];  // its registers (big-endian on the bus)
}  // namespace shim

class TwoWire {
 public:
  void begin() {}
  void beginTransmission(uint8_t addr) {
    addr_ = addr;
    n_ = 0;
  }
  size_t write(uint8_t b) {
    if (n_++ == 0) reg_ = b & 7;
    return 1;
  }
  uint8_t endTransmission(bool = true) { return shim::i2c_present[addr_] ? 0 : 2; }  // 2: address NACK
  uint8_t requestFrom(uint8_t addr, uint8_t n) {
    addr_ = addr;
    pos_ = 0;
    avail_ = shim::i2c_present[addr] ? n : 0;
    return avail_;
  }
  int available() { return avail_ - pos_; }
  int read() {
    if (pos_ >= avail_) return -1;
    uint16_t v = shim::i2c_reg[addr_][reg_];
    return (pos_++ == 0) ? (v >> 8) : (v & 0xFF);
  }

 private:
  uint8_t addr_ = 0, reg_ = 0, n_ = 0;
  int pos_ = 0, avail_ = 0;
};
extern TwoWire Wire;
