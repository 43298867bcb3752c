# S2 (paper Table II): reference network (210 E hidden, 0/20/40 Hz encoding), M-RM-STDP.
network: {hidden: reference, frequency_table: reference, reduced_bound_synapses: none}
plasticity: {rule: multiplicative}
reward: {k: 1.3}
