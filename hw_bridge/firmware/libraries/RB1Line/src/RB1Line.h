// RB1Line.h - the line framing shared by the hw_bridge reference sketches (RB1, DT1, PV1).
//
// One message per line (hw_bridge/PROTOCOL.md):   <VERB> <seq> [<field> ...] *<CRC>\n
// CRC-8/SMBUS (poly 0x07, init 0) over the bytes before " *", two upper-case hex digits.
// rb1::poll() reads Serial, checks every complete line exactly like the host's decoder
// (hw_bridge/protocol.py, hw_bridge/dtpm.py: same checks, same order, same NAK reason and seq)
// and calls the sketch's handler with each valid host command; damaged lines are answered
// NAK CRC / FRAME / SYNTAX / VERB here. The handler checks the field count (NAK LEN) and the
// latches (NAK ESTOP) itself. Lengths are explicit, so a NUL byte in a line is a FRAME error.
//
// Install: copy this folder to the Arduino libraries folder, or
// `arduino-cli compile --library hw_bridge/firmware/libraries/RB1Line ...`.
#pragma once
#include <Arduino.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

namespace rb1 {

const size_t MAX_LINE = 256;    // bytes including '\n' (MAX_LINE_BYTES on the host)
const uint8_t MAX_FIELDS = 16;  // fields kept per line; more are still checked and counted
const unsigned long SEQ_MAX = 65535UL;

// One protocol: its host verbs, and the one verb whose fields are integers (-?[0-9]{1,5}).
// intMin..intMax: field counts the decoder accepts for it (RB1 SET: 1..16), else NAK SYNTAX.
struct Protocol {
  const char *const *verbs;
  uint8_t nVerbs;
  const char *intVerb;
  uint8_t intMin;
  uint8_t intMax;
};

// A valid host command: verb (one of Protocol::verbs), seq, field count and the first fields.
struct Command {
  const char *verb;
  unsigned int seq;
  uint8_t nFields;
  char *fields[MAX_FIELDS];
};

inline uint8_t crc8(const char *data, size_t n) {
  uint8_t crc = 0;
  for (size_t i = 0; i < n; i++) {
    crc ^= (uint8_t)data[i];
    for (uint8_t b = 0; b < 8; b++) crc = (crc & 0x80) ? (uint8_t)((crc << 1) ^ 0x07) : (uint8_t)(crc << 1);
  }
  return crc;
}

inline void sendLine(const char *body) {
  char tail[6];
  snprintf(tail, sizeof(tail), " *%02X", crc8(body, strlen(body)));
  Serial.print(body);
  Serial.print(tail);
  Serial.print('\n');
}

inline void sendNak(unsigned int seq, const char *reason) {
  char body[32];
  snprintf(body, sizeof(body), "NAK %u %s", seq, reason);
  sendLine(body);
}

inline void sendAck(unsigned int seq) {
  char body[16];
  snprintf(body, sizeof(body), "ACK %u", seq);
  sendLine(body);
}

// Appends " <value>" to body; false when it does not fit.
inline bool appendLong(char *body, size_t size, long value) {
  size_t len = strlen(body);
  int n = snprintf(body + len, size - len, " %ld", value);
  return n > 0 && (size_t)n < size - len;
}

inline bool isDigit(char c) { return c >= '0' && c <= '9'; }

// "-?[0-9]{1,5}" -> *out; false on anything else.
inline bool parseInt5(const char *s, long *out) {
  bool neg = (s[0] == '-');
  const char *d = neg ? s + 1 : s;
  size_t n = strlen(d);
  if (n == 0 || n > 5) return false;
  for (size_t i = 0; i < n; i++)
    if (!isDigit(d[i])) return false;
  long v = atol(d);
  *out = neg ? -v : v;
  return true;
}

inline bool isFieldChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || isDigit(c) || c == '_' || c == '.' || c == '-';
}

// Seq of a damaged line (hw_bridge.protocol.seq_of of the text before the first " *"): the
// second space-separated token if it is 1-5 digits and at most 65535, else 0.
inline unsigned int nakSeq(const char *s, size_t n) {
  size_t end = n;
  for (size_t i = 0; i + 1 < n; i++) {
    if (s[i] == ' ' && s[i + 1] == '*') { end = i; break; }
  }
  size_t a = 0;
  while (a < end && s[a] != ' ') a++;
  if (a >= end) return 0;
  size_t b = ++a;
  while (b < end && s[b] != ' ') b++;
  if (b == a || b - a > 5) return 0;
  unsigned long v = 0;
  for (size_t i = a; i < b; i++) {
    if (!isDigit(s[i])) return 0;
    v = v * 10 + (unsigned long)(s[i] - '0');
  }
  return v <= SEQ_MAX ? (unsigned int)v : 0;
}

// Checks one line (n bytes before its '\n'; modified in place). Returns true with *cmd for a
// valid host command; otherwise it has answered the NAK and returns false.
inline bool decode(char *s, size_t n, const Protocol &p, Command *cmd) {
  if (n > 0 && s[n - 1] == '\r') n--;
  const unsigned int guess = nakSeq(s, n);
  if (n == 0) { sendNak(guess, "FRAME"); return false; }
  for (size_t i = 0; i < n; i++) {
    if ((uint8_t)s[i] < 0x20 || (uint8_t)s[i] > 0x7E) { sendNak(guess, "FRAME"); return false; }
  }
  size_t star = n;  // the last " *"
  for (size_t i = n - 1; i > 0; i--) {
    if (s[i - 1] == ' ' && s[i] == '*') { star = i - 1; break; }
  }
  if (star == n || n - star != 4) { sendNak(guess, "FRAME"); return false; }
  for (size_t i = star + 2; i < n; i++) {
    if (!(isDigit(s[i]) || (s[i] >= 'A' && s[i] <= 'F'))) { sendNak(guess, "FRAME"); return false; }
  }
  s[n] = '\0';
  if ((uint8_t)strtoul(s + star + 2, NULL, 16) != crc8(s, star)) { sendNak(guess, "CRC"); return false; }
  s[star] = '\0';
  // Tokens separated by single spaces: none may be empty, at least verb and seq.
  uint8_t nTokens = 0;
  for (size_t i = 0; i <= star; i++) {
    if (i == star || s[i] == ' ') {
      if (i == 0 || s[i - 1] == '\0') { sendNak(guess, "SYNTAX"); return false; }
      nTokens++;
      s[i] = '\0';
    }
  }
  if (nTokens < 2) { sendNak(guess, "SYNTAX"); return false; }
  const char *verb = s;
  bool deviceVerb = !strcmp(verb, "ACK") || !strcmp(verb, "NAK");
  cmd->verb = NULL;
  for (uint8_t i = 0; i < p.nVerbs; i++) {
    if (!strcmp(verb, p.verbs[i])) cmd->verb = p.verbs[i];
  }
  if (cmd->verb == NULL && !deviceVerb) { sendNak(guess, "VERB"); return false; }
  char *tok = s + strlen(s) + 1;
  size_t seqLen = strlen(tok);
  bool seqOk = seqLen >= 1 && seqLen <= 5;
  for (size_t i = 0; seqOk && i < seqLen; i++) seqOk = isDigit(tok[i]);
  if (!seqOk || strtoul(tok, NULL, 10) > SEQ_MAX) { sendNak(guess, "SYNTAX"); return false; }
  cmd->seq = (unsigned int)strtoul(tok, NULL, 10);
  cmd->nFields = 0;
  bool ints = cmd->verb != NULL && p.intVerb != NULL && !strcmp(verb, p.intVerb);
  bool allInts = true;
  for (uint8_t k = 2; k < nTokens; k++) {
    tok += strlen(tok) + 1;
    for (const char *c = tok; *c; c++) {
      if (!isFieldChar(*c)) { sendNak(guess, "SYNTAX"); return false; }
    }
    long ignored;
    if (!parseInt5(tok, &ignored)) allInts = false;
    if (cmd->nFields < MAX_FIELDS) cmd->fields[cmd->nFields] = tok;
    cmd->nFields++;
  }
  if (ints) {
    if (cmd->nFields < p.intMin || cmd->nFields > p.intMax || !allInts) { sendNak(guess, "SYNTAX"); return false; }
  } else if (cmd->verb != NULL && cmd->nFields != 0) {
    sendNak(guess, "SYNTAX");
    return false;
  } else if (!strcmp(verb, "NAK") && cmd->nFields != 1) {
    sendNak(guess, "SYNTAX");
    return false;
  }
  if (deviceVerb) { sendNak(cmd->seq, "VERB"); return false; }  // a reply sent to the device
  return true;
}

// Receive buffer: call poll() from loop(); handler(cmd) runs for every valid host command.
class Receiver {
 public:
  template <typename Handler>
  void poll(const Protocol &p, Handler handler) {
    while (Serial.available() > 0) {
      char c = (char)Serial.read();
      if (c == '\n') {
        Command cmd;
        if (overflow_) {
          sendNak(nakSeq(buf_, len_), "FRAME");
        } else if (decode(buf_, len_, p, &cmd)) {
          handler(cmd);
        }
        len_ = 0;
        overflow_ = false;
      } else if (len_ < MAX_LINE - 1) {
        buf_[len_++] = c;
      } else {
        overflow_ = true;
      }
    }
  }

 private:
  char buf_[MAX_LINE + 1];
  size_t len_ = 0;
  bool overflow_ = false;
};

}  // namespace rb1
