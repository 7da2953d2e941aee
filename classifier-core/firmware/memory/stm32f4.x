/* A typical STM32F4 (for instance STM32F407VG / F405: 1 MiB flash at 0x08000000, 128 KiB of
   main SRAM at 0x20000000; the 64 KiB CCM RAM at 0x10000000 is not used). Select it with
   FIRMWARE_MEMORY=stm32f4 (see README.md). The stack grows down from the top of RAM. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
