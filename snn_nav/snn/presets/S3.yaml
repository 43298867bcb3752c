# S3 (paper Table II): proposed network (104 E + 104 I hidden, 0/50/100 Hz), A-RM-STDP.
network: {hidden: proposed, frequency_table: proposed, reduced_bound_synapses: onto_hidden_I}
plasticity: {rule: additive}
reward: {k: 0.3}
