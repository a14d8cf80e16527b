# slosh liquid model: equivalent spherical pendulum of the first sloshing mode
# omega_n: natural frequency (rad/s); xi: damping ratio (-); *_std: standard errors
omega_n: 22.70799991782429
xi: 0.007282594675769944
frequency_hz: 3.61409
xi_is_estimate: true
source: 'tank theory, upright cylinder R = 0.035 m, h = 0.08 m; xi: Mikishev-Dorozhkin
  estimate (+-30 %), milk, nu = 1.7e-06 m^2/s'
container:
  radius: 0.035
  fill: 0.08
liquid:
  name: milk
  nu_m2ps: 1.7e-06
