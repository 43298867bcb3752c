"""snn_nav: reward-modulated STDP collision avoidance (Shim and Li, IJCNN 2017)."""

__version__ = '0.1.0'
