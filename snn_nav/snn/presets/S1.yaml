# S1 (paper Table II): reference network (210 E hidden, 0/20/40 Hz encoding), A-RM-STDP.
network: {hidden: reference, frequency_table: reference, reduced_bound_synapses: none}
# gamma_A tuned for this network (seeds 1000-1002, scenarios 1-2; docs/results.md): its
# 0/20/40 Hz inputs give less eligibility than S3's, 2.5e-5 hardly learned here.
plasticity: {rule: additive, gamma_additive: 1.0e-4}
reward: {k: 0.3}
