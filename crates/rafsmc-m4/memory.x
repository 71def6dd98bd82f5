/* QEMU mps2-an386 (Cortex-M4F): 4 MiB ZBT SSRAM1 at 0 holds code and the test vectors, 4 MiB
   SSRAM2/3 at 0x2000_0000 data and the stack. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
