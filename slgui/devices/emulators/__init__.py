"""Wire-level emulators of the real devices, used by tests, demos and emulated profiles.

* ``trigger_firmware.TriggerFirmwareEmulator`` — the trigger sketch in
  ``resources/firmware/slgui_trigger`` on a pty pair (talk to ``emulator.port`` with pyserial).
* ``gcs_stage.GCSStageEmulator`` — a PI GCS (subset) stage/focus controller on a pty.
* ``dlpc350_fake.FakeDLPC350`` — the LightCrafter 4500 USB-HID command set, byte level.

Import the submodule you need; this package imports nothing heavy.
"""
