// Host shim of the few Arduino calls the sketch makes, so that the sketch compiles and runs on a PC.
#pragma once
#include <stdint.h>
#include <stddef.h>
#include <deque>
#include <vector>

#define HIGH 1
#define LOW 0
#define OUTPUT 1
#define LED_BUILTIN 14

extern uint32_t host_micros;  // the test sets the clock
inline uint32_t micros() { return host_micros; }
extern int host_led;
inline void pinMode(int, int) {}
inline void digitalWrite(int, int v) { host_led = v; }

// A serial port whose input the test fills and whose output it reads.
class HardwareSerial {
 public:
  void begin(unsigned long baud) { this->baud = baud; }
  int available() { return (int)rx.size(); }
  int read() { if (rx.empty()) return -1; int b = rx.front(); rx.pop_front(); return b; }
  size_t write(const uint8_t* d, size_t n) { tx.insert(tx.end(), d, d + n); return n; }
  unsigned long baud = 0;
  std::deque<uint8_t> rx;
  std::vector<uint8_t> tx;
};
extern HardwareSerial Serial, Serial1, Serial2;
