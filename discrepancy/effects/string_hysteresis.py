"""The string dissipates energy of its own: a rate-independent material hysteresis of the nylon
(Text S2: the damping the seed's FE misses at 90 deg, where friction cannot explain it).

The hysteretic string law of ccpj/string_law.py (an Iwan stack on the elastic law of
string.hysteretic_base_law, linear by default: set it to "ogden" in the base configuration
for an Ogden string); the parameter is its loss factor at string.loss_strain_amplitude.
Off value 0: exactly the elastic string (the model as it stands)."""
from discrepancy.effects import Effect

EFFECT = Effect("string_hysteresis", "string.loss_factor", (0.0, 0.3), False,
                "loss factor of the string's material hysteresis, W_D / (pi F_a x_a) at the reference strain amplitude",
                "0 = the seed's elastic FE string; nylon 6,6 at room temperature: tan delta about 0.02-0.1 "
                "(handbook DMA range, higher when moist); 0.3 leaves room above it and stays below the 0.37 "
                "the law's Iwan stack can dissipate",
                switch=("string.axial_law=hysteretic",))
