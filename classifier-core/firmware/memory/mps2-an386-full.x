/* QEMU `mps2-an386` with all of its memory: 4 MiB of ZBT SSRAM1 for code at 0x00000000 and 4 MiB
   of SSRAM2/3 for data at 0x20000000. Only for images that do not fit the STM32F4's lengths
   (memory/mps2-an386.x), to measure by how much: their RAM and flash figures are over that
   part's. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4096K
  RAM   : ORIGIN = 0x20000000, LENGTH = 4096K
}
