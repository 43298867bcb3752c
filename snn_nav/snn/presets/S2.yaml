# S2 (paper Table II): reference network (210 E hidden, 0/20/40 Hz encoding), M-RM-STDP.
network: {hidden: reference, frequency_table: reference, reduced_bound_synapses: none}
# gamma_M tuned for this network (seeds 1000-1002, scenarios 1-2; docs/results.md): its
# 0/20/40 Hz inputs give less eligibility than S4's, 3e-6 hardly learned here.
plasticity: {rule: multiplicative, gamma_multiplicative: 3.0e-5}
reward: {k: 1.3}
