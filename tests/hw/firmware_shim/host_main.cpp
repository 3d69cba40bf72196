// Runs regulator_bridge.ino on the host. stdin: one input per line.
//   a protocol line         -> fed to the sketch (with its '\n'), then loop() runs
//   "#T <ms>"               -> millis() advances by <ms>, then loop() runs
//   "#PWM <pin>"            -> prints "PWM <pin> <value>"
// Everything the sketch writes to Serial goes to stdout as it is produced.
#include "Arduino.h"

namespace shim {
std::string rx, tx;
unsigned long now_ms = 0;
int pwm[32];
int adc = 0;
}  // namespace shim
ShimSerial Serial;

#include SKETCH

static void flush_tx() {
  fputs(shim::tx.c_str(), stdout);
  fflush(stdout);
  shim::tx.clear();
}

int main() {
  setup();
  static char line[4096];
  while (fgets(line, sizeof(line), stdin) != NULL) {
    if (line[0] == '#') {
      if (!strncmp(line, "#T ", 3)) {
        shim::now_ms += strtoul(line + 3, NULL, 10);
        loop();
      } else if (!strncmp(line, "#PWM ", 5)) {
        int pin = atoi(line + 5);
        printf("PWM %d %d\n", pin, shim::pwm[pin]);
      }
    } else {
      shim::rx += line;
      loop();
    }
    flush_tx();
  }
  return 0;
}
