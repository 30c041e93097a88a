"""The pot experiment on the generic engine (``dem``): the paper's pot packed into its frustum
(``pot``), the drop test on the steel plate (``drop``), the virtual pressure sensor (``sensor``) and the
effective-contact emulator of the drops (``effective_contact``)."""
