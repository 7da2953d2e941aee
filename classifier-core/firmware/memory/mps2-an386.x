/* QEMU `mps2-an386` (Arm MPS2 board, AN386 image: Cortex-M4 with FPU). Code runs from ZBT SSRAM1
   at 0x00000000 (QEMU loads the ELF there and takes SP and the reset vector from its first two
   words); data from ZBT SSRAM2/3 at 0x20000000. The board has 4 MiB of each; the lengths here are
   those of a typical STM32F4 (memory/stm32f4.x) so that an image that links for QEMU fits that
   part too. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
