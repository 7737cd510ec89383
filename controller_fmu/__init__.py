"""The adaptive FO-NFTSM controller with the AFSMDO observer (controllers 1 to 4 of the paper)."""
