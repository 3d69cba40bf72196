// Runs one reference sketch (-DSKETCH="path.ino") on the host. stdin: one input per line.
//   a protocol line          -> fed to the sketch (with its '\n', NUL bytes kept), then loop() runs
//   "#T <ms>"                -> millis() advances by <ms>, then loop() runs
//   "#PWM <pin>"             -> prints "PWM <pin> <analogWrite value>"
//   "#PIN <pin>"             -> prints "PIN <pin> <digitalWrite value>"
//   "#SERVO <pin>"           -> prints "SERVO <pin> <us>" or "SERVO <pin> OFF" (detached)
//   "#ADC <pin> <value>"     -> analogRead(pin) returns value from now on
//   "#I2C <addr> <reg> <v>"  -> the I2C device at addr answers, its register reg holds v
//   "#I2COFF <addr>"         -> the I2C device at addr stops answering
// Everything the sketch writes to Serial goes to stdout as it is produced.
#include <stdio.h>
#include <sys/types.h>

#include "Arduino.h"
#include "Wire.h"

namespace shim {
std::string rx, tx;
unsigned long now_ms = 0;
int pwm[32];
int dout[32];
int adc = 0;
int adc_pin[32];
int servo_us[32];
bool i2c_present[128];
uint16_t i2c_reg[128][8];
}  // namespace shim
ShimSerial Serial;
TwoWire Wire;

#include SKETCH

static void flush_tx() {
  fwrite(shim::tx.data(), 1, shim::tx.size(), stdout);
  fflush(stdout);
  shim::tx.clear();
}

int main() {
  for (int i = 0; i < 32; i++) shim::adc_pin[i] = shim::servo_us[i] = -1;
  setup();
  char *line = NULL;
  size_t cap = 0;
  ssize_t n;
  while ((n = getline(&line, &cap, stdin)) > 0) {
    if (line[0] == '#') {
      if (!strncmp(line, "#T ", 3)) {
        shim::now_ms += strtoul(line + 3, NULL, 10);
        loop();
      } else if (!strncmp(line, "#PWM ", 5)) {
        int pin = atoi(line + 5);
        printf("PWM %d %d\n", pin, shim::pwm[pin]);
      } else if (!strncmp(line, "#PIN ", 5)) {
        int pin = atoi(line + 5);
        printf("PIN %d %d\n", pin, shim::dout[pin]);
      } else if (!strncmp(line, "#SERVO ", 7)) {
        int pin = atoi(line + 7);
        if (shim::servo_us[pin] < 0) printf("SERVO %d OFF\n", pin);
        else printf("SERVO %d %d\n", pin, shim::servo_us[pin]);
      } else if (!strncmp(line, "#ADC ", 5)) {
        int pin, value;
        if (sscanf(line + 5, "%d %d", &pin, &value) == 2) shim::adc_pin[pin] = value;
      } else if (!strncmp(line, "#I2C ", 5)) {
        int addr, reg, value;
        if (sscanf(line + 5, "%i %i %i", &addr, &reg, &value) == 3) {
          shim::i2c_present[addr & 127] = true;
          shim::i2c_reg[addr & 127][reg & 7] = (uint16_t)value;
        }
      } else if (!strncmp(line, "#I2COFF ", 8)) {
        shim::i2c_present[strtoul(line + 8, NULL, 0) & 127] = false;
      }
    } else {
      shim::rx.append(line, (size_t)n);
      loop();
    }
    flush_tx();
  }
  free(line);
  return 0;
}
