// Host (Linux/macOS) stand-in for the few Arduino APIs slgui_trigger.ino uses, so the
// real sketch can be compiled with g++ and driven over a pty by the test-suite.
// Serial = stdin/stdout (raw bytes), micros() = CLOCK_MONOTONIC, digitalWrite() logs
// edges of every pin as "<micros> <pin> <level>" lines to $SLGUI_TRIG_EDGES (if set),
// SIGUSR1 raises the START_IN pin (pin 2) once, as an external start edge.
#pragma once
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define HIGH 1
#define LOW 0
#define INPUT 0
#define OUTPUT 1

unsigned long micros();
void pinMode(int pin, int mode);
void digitalWrite(int pin, int level);
int digitalRead(int pin);

class HostSerial {
 public:
  void begin(unsigned long baud);
  int available();
  int read();
  void print(const char *s);
  void print(unsigned long v);
  void print(long v);
  void print(int v);
  void print(unsigned int v);
};

extern HostSerial Serial;
